// builtin:mesh, the procedural mesh scene (mesh_scene.h): a bumpy blob, a torus knot, a chrome
// sphere and an arc of small spheres on a reflective checkerboard, about 160k triangles. Every
// object touches or nearly touches the ground, so contact shadows, ambient occlusion and
// reflections all show.
#include <cmath>
#include <numbers>

#include "base/check.h"
#include "mesh/mesh_scene.h"

namespace ibrac {
namespace {

constexpr double kPi = std::numbers::pi;

enum : uint16_t {
  kGroundLight = 0,
  kGroundDark,
  kBlob,
  kKnot,
  kChrome,
  kBeadBlue,
  kBeadWhite,
  kMaterialCount
};

// A smooth, deterministic bump field on the unit sphere: a few sinusoids of the direction.
double bumps(const Vec3& n) {
  return 0.55 * std::sin(5.0 * n.x + 1.3) * std::sin(4.0 * n.y + 0.4) * std::sin(6.0 * n.z + 2.1) +
         0.30 * std::sin(11.0 * n.x - 7.0 * n.z + 0.7) * std::cos(9.0 * n.y + 1.9) +
         0.15 * std::sin(23.0 * n.y + 17.0 * n.x) * std::sin(19.0 * n.z - 0.5);
}

void append_bumpy_sphere(TriangleMesh* mesh, Vec3 center, double radius, double amplitude,
                         int segments, uint16_t material) {
  const size_t first = mesh->positions.size();
  append_uv_sphere(mesh, center, 1.0, segments, material);
  for (size_t i = first; i < mesh->positions.size(); ++i) {
    const Vec3 n = normalize(mesh->positions[i] - center);
    mesh->positions[i] = center + n * (radius * (1.0 + amplitude * bumps(n)));
  }
}

// A (p, q) torus knot in the plane z = const, swept by a circle of radius `tube`.
void append_torus_knot(TriangleMesh* mesh, Vec3 center, double scale, double tube, int p, int q,
                       int segments, int sides, uint16_t material) {
  auto curve = [&](double t) {
    const double r = 2.0 + std::cos(q * t);
    return Vec3(r * std::cos(p * t), r * std::sin(p * t), std::sin(q * t)) * scale;
  };
  const uint32_t base = static_cast<uint32_t>(mesh->positions.size());
  const size_t first_tri = mesh->triangles.size();
  for (int i = 0; i < segments; ++i) {
    const double t = 2 * kPi * i / segments;
    const double h = 1e-4;
    const Vec3 tangent = normalize(curve(t + h) - curve(t - h));
    // The tangent's z part is at most 3/2 of its xy part, so z is never parallel to it.
    const Vec3 binormal = normalize(cross(tangent, Vec3(0, 0, 1)));
    const Vec3 normal = cross(binormal, tangent);
    const Vec3 c = center + curve(t);
    for (int j = 0; j < sides; ++j) {
      const double a = 2 * kPi * j / sides;
      mesh->positions.push_back(c + (normal * std::cos(a) + binormal * std::sin(a)) * tube);
    }
  }
  auto at = [&](int i, int j) {
    return base + static_cast<uint32_t>((i % segments) * sides + (j % sides));
  };
  for (int i = 0; i < segments; ++i) {
    for (int j = 0; j < sides; ++j) {
      mesh->triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh->triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  mesh->material_of_triangle.resize(first_tri, 0);
  mesh->material_of_triangle.resize(mesh->triangles.size(), material);
}

}  // namespace

MeshScene builtin_mesh_scene() {
  MeshScene scene;
  TriangleMesh& mesh = scene.mesh;
  mesh.materials.resize(kMaterialCount);
  mesh.materials[kGroundLight] = {Vec3(0.70, 0.70, 0.68), 0.2, 80, 0.30};
  mesh.materials[kGroundDark] = {Vec3(0.16, 0.17, 0.20), 0.2, 80, 0.30};
  mesh.materials[kBlob] = {Vec3(0.78, 0.22, 0.16), 0.45, 60, 0.0};
  mesh.materials[kKnot] = {Vec3(0.85, 0.62, 0.22), 0.7, 90, 0.12};
  mesh.materials[kChrome] = {Vec3(0.12, 0.12, 0.13), 0.9, 200, 0.85};
  mesh.materials[kBeadBlue] = {Vec3(0.15, 0.34, 0.78), 0.5, 70, 0.0};
  mesh.materials[kBeadWhite] = {Vec3(0.85, 0.85, 0.82), 0.5, 70, 0.0};

  const double half = 3.0;
  append_checker_quad(&mesh, Vec3(-half, 0, half), Vec3(2 * half, 0, 0), Vec3(0, 0, -2 * half), 12,
                      12, kGroundLight, kGroundDark);
  scene.ground_end = static_cast<uint32_t>(mesh.triangles.size());
  append_bumpy_sphere(&mesh, Vec3(-1.15, 0.70, 0.1), 0.66, 0.07, 288, kBlob);
  append_torus_knot(&mesh, Vec3(1.15, 1.08, -0.35), 0.3, 0.11, 2, 3, 768, 24, kKnot);
  append_uv_sphere(&mesh, Vec3(0.25, 0.42, 1.15), 0.42, 128, kChrome);
  // An arc of beads behind the two main objects.
  for (int i = 0; i < 11; ++i) {
    const double a = kPi * (0.15 + 0.7 * i / 10.0);
    const Vec3 c(2.1 * std::cos(a), 0.2, -0.6 - 1.6 * std::sin(a));
    append_uv_sphere(&mesh, c, 0.2, 48, (i % 2 == 0) ? kBeadBlue : kBeadWhite);
  }
  scene.ambient = Vec3(0.18, 0.19, 0.23);
  scene.background = Rgb8{24, 26, 32};
  return scene;
}

std::shared_ptr<const ModelRenderer> make_builtin_mesh(const MeshSettings& settings) {
  auto renderer = make_mesh_renderer(builtin_mesh_scene(), settings);
  IBRAC_CHECK(renderer.ok());
  return std::move(renderer).value();
}

}  // namespace ibrac
