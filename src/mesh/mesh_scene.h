// Mesh scenes and their model renderer R_M: triangle meshes ray-cast with Embree, Whitted style.
//
// A MeshScene is triangles with materials plus point lights. The renderer built from it is a
// pure function of (scene, settings, camera, pixel) as model_renderer.h demands: Embree's BVH
// is built once and then only read; ambient-occlusion rays are seeded by a hash of the pixel
// and the camera's exact numbers. Shading: point lights with shadow rays, Blinn-Phong, mirror
// reflection up to MeshSettings::max_bounces for materials with mirror > 0, and optional
// ambient occlusion (MeshSettings::ao_samples cosine-weighted rays of length
// ao_radius * bounding radius) on the ambient term. A pixel's depth is the view depth of the
// primary hit (base/camera.h), recomputed in double against the hit triangle's plane.
//
// Mesh files (OBJ, PLY, STL, glTF/GLB, OFF, each optionally gzipped) are read with assimp and
// placed in a fixed frame: turned so that MeshSettings::up is +y, centered horizontally at the
// origin, resting on y = 0, largest side 2.0 units, on a slightly reflective checkered ground
// plane unless MeshSettings::floor is off (mesh/mesh_loader.h).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "base/image.h"
#include "base/status.h"
#include "base/vec3.h"
#include "mesh/mesh_settings.h"
#include "render/model_renderer.h"

namespace ibrac {

// Albedo is linear RGB. `mirror` is the reflectance of the perfect-mirror part (0..1): the
// shaded color is (1 - mirror) * local + mirror * reflected while bounces remain.
struct Material {
  Vec3 albedo{0.8, 0.8, 0.8};
  double specular = 0.2;
  double shininess = 40;
  double mirror = 0.0;
};

struct TriangleMesh {
  std::vector<Vec3> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from the front
  std::vector<uint16_t> material_of_triangle;      // empty: all material 0
  std::vector<Material> materials;                 // empty: one default material
};

// Intensity is linear RGB radiance scale; no distance falloff (scenes are normalized).
struct PointLight {
  Vec3 position;
  Vec3 intensity{1, 1, 1};
};

struct MeshScene {
  TriangleMesh mesh;
  std::vector<PointLight> lights;  // empty: two default lights placed from the bounds
  Vec3 ambient{0.08, 0.08, 0.09};  // linear; scaled by ambient occlusion when that is on
  Rgb8 background{24, 26, 32};
  // Triangles [ground_begin, ground_end) are the ground plane: clipping leaves them, and the
  // clip's fractions refer to the bounds of the other triangles (the model itself).
  uint32_t ground_begin = 0, ground_end = 0;
  // The default camera frames the model alone, not its ground (mesh files: their floor is
  // 2.2 times the part's footprint, and framed whole it left a tall part a third of the view).
  // The built-in scene is composed with its floor in view.
  bool frame_model = false;
};

// True for .obj .ply .stl .gltf .glb .off and every other extension assimp reads (and these
// + .gz), case-insensitive.
bool is_mesh_file(const std::string& path);

struct SniffedFile;  // fileio/file_format.h

// Reads a mesh file, places it on a ground plane, and builds its renderer. `as`: the format
// the file's bytes show, read as that (mesh_loader.h); null: by its extension.
StatusOr<std::shared_ptr<const ModelRenderer>> load_mesh_scene(const std::string& path,
                                                               const MeshSettings& settings,
                                                               const SniffedFile* as = nullptr);

// builtin:mesh: a procedural scene of about 160k triangles on a mirror-ish checkered ground.
std::shared_ptr<const ModelRenderer> make_builtin_mesh(const MeshSettings& settings);
// The scene behind make_builtin_mesh().
MeshScene builtin_mesh_scene();

// For tests: renderer over an in-memory scene; fails on an empty mesh or non-finite vertices
// (also on out-of-range vertex or material indices).
StatusOr<std::shared_ptr<const ModelRenderer>> make_mesh_renderer(MeshScene scene,
                                                                  const MeshSettings& settings);

// The lights a scene without lights gets: a warm key light and a cool fill light above the
// box, both casting shadows.
std::vector<PointLight> default_lights(const Aabb& bounds);

// Geometry helpers for tests and the built-in scene. Triangles face outwards (sphere) or
// along cross(edge_u, edge_v) (quad).
void append_uv_sphere(TriangleMesh* mesh, Vec3 center, double radius, int segments,
                      uint16_t material = 0);
void append_quad(TriangleMesh* mesh, Vec3 corner, Vec3 edge_u, Vec3 edge_v, uint16_t material = 0);
// A quad split into nu x nv cells whose materials alternate between material_a and
// material_b like a checkerboard.
void append_checker_quad(TriangleMesh* mesh, Vec3 corner, Vec3 edge_u, Vec3 edge_v, int nu, int nv,
                         uint16_t material_a, uint16_t material_b);

// The box around every vertex that some triangle uses.
Aabb triangle_bounds(const TriangleMesh& mesh);

}  // namespace ibrac
