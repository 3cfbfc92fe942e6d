// Shared helpers of the codec tests: small real scenes built with the mesh and volume renderers.
#pragma once

#include <memory>
#include <string>

#include "base/camera.h"
#include "mesh/mesh_scene.h"
#include "scene/render_settings.h"
#include "volume/volume_scene.h"

namespace ibrac::testing {

inline RenderSettings fast_settings() {
  RenderSettings s = settings_for_quality(Quality::kFast);
  s.mesh.ao_samples = 0;
  s.mesh.max_bounces = 0;
  return s;
}

// The fast settings with a coarser volume step (1.5 voxels): cheap renders for the codec tests.
inline RenderSettings coarse_settings() {
  RenderSettings s = fast_settings();
  s.volume.step_voxels = 1.5;
  return s;
}

// builtin:mesh ("mesh") or builtin:volume (anything else) at coarse_settings().
inline std::shared_ptr<const ModelRenderer> coarse_builtin(const std::string& name) {
  const RenderSettings s = coarse_settings();
  return name == "mesh" ? make_builtin_mesh(s.mesh) : make_builtin_volume(s.volume);
}

// A camera on a circle around the y axis through `center`, `degrees` from +z.
inline Camera orbit_camera(const Vec3& center, double distance, double degrees, int w, int h,
                           double focal) {
  const double a = degrees * 3.14159265358979323846 / 180.0;
  const Vec3 eye = center + Vec3{distance * std::sin(a), 0.0, distance * std::cos(a)};
  return look_at(eye, center, {0, 1, 0}, focal, w, h);
}

inline std::shared_ptr<const ModelRenderer> must(StatusOr<std::shared_ptr<const ModelRenderer>> r) {
  if (!r.ok()) {
    std::fprintf(stderr, "scene failed: %s\n", r.status().message().c_str());
    std::abort();
  }
  return r.value();
}

// A red sphere over a mirror floor (a checker quad, the scene's ground): the reflection is
// view-dependent, so references mark pixels (bitstream.md 5.6, 6.8) once MeshSettings ask for
// marks and a bounce.
inline MeshScene mirror_sphere_scene() {
  MeshScene scene;
  scene.mesh.materials = {Material{{0.3, 0.3, 0.3}, 0.0, 10, 0.8},
                          Material{{0.8, 0.2, 0.1}, 0.0, 10, 0.0}};
  append_checker_quad(&scene.mesh, Vec3(-2, 0, 2), Vec3(4, 0, 0), Vec3(0, 0, -4), 2, 2, 0, 0);
  append_uv_sphere(&scene.mesh, Vec3(0, 0.6, 0), 0.5, 24, 1);
  scene.ground_begin = 0;
  scene.ground_end = 4;
  return scene;
}

}  // namespace ibrac::testing
