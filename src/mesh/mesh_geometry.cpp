// Geometry helpers of mesh_scene.h: spheres, quads, checkerboards, bounds.
#include <cmath>
#include <numbers>

#include "base/check.h"
#include "mesh/mesh_scene.h"

namespace ibrac {
namespace {

// Keeps material_of_triangle either empty (all material 0) or one entry per triangle, then
// records `material` for the triangles appended since `first_new`.
void assign_material(TriangleMesh* mesh, size_t first_new, uint16_t material) {
  if (mesh->material_of_triangle.empty() && material == 0) return;
  mesh->material_of_triangle.resize(first_new, 0);
  mesh->material_of_triangle.resize(mesh->triangles.size(), material);
}

uint32_t vertex_count(const TriangleMesh& mesh) {
  IBRAC_CHECK_LT(mesh.positions.size(), size_t{0xffffffffu});
  return static_cast<uint32_t>(mesh.positions.size());
}

}  // namespace

void append_uv_sphere(TriangleMesh* mesh, Vec3 center, double radius, int segments,
                      uint16_t material) {
  IBRAC_CHECK_LE(3, segments);
  const int rings = std::max(2, segments / 2);
  const size_t first_tri = mesh->triangles.size();
  const uint32_t north = vertex_count(*mesh);
  mesh->positions.push_back(center + Vec3(0, radius, 0));
  // Ring r (1..rings-1) at polar angle pi*r/rings; column s at azimuth 2*pi*s/segments.
  for (int r = 1; r < rings; ++r) {
    const double theta = std::numbers::pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * std::numbers::pi * s / segments;
      mesh->positions.push_back(center + Vec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                                              -std::sin(theta) * std::sin(phi)) *
                                             radius);
    }
  }
  const uint32_t south = vertex_count(*mesh);
  mesh->positions.push_back(center - Vec3(0, radius, 0));
  auto at = [&](int r, int s) {
    return north + 1 + static_cast<uint32_t>((r - 1) * segments + (s % segments));
  };
  for (int s = 0; s < segments; ++s) {
    mesh->triangles.push_back({north, at(1, s), at(1, s + 1)});
    mesh->triangles.push_back({south, at(rings - 1, s + 1), at(rings - 1, s)});
  }
  for (int r = 1; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      mesh->triangles.push_back({at(r, s), at(r + 1, s), at(r + 1, s + 1)});
      mesh->triangles.push_back({at(r, s), at(r + 1, s + 1), at(r, s + 1)});
    }
  }
  assign_material(mesh, first_tri, material);
}

void append_quad(TriangleMesh* mesh, Vec3 corner, Vec3 edge_u, Vec3 edge_v, uint16_t material) {
  const size_t first_tri = mesh->triangles.size();
  const uint32_t b = vertex_count(*mesh);
  mesh->positions.push_back(corner);
  mesh->positions.push_back(corner + edge_u);
  mesh->positions.push_back(corner + edge_u + edge_v);
  mesh->positions.push_back(corner + edge_v);
  mesh->triangles.push_back({b, b + 1, b + 2});
  mesh->triangles.push_back({b, b + 2, b + 3});
  assign_material(mesh, first_tri, material);
}

void append_checker_quad(TriangleMesh* mesh, Vec3 corner, Vec3 edge_u, Vec3 edge_v, int nu, int nv,
                         uint16_t material_a, uint16_t material_b) {
  IBRAC_CHECK_LE(1, nu);
  IBRAC_CHECK_LE(1, nv);
  const size_t first_tri = mesh->triangles.size();
  const uint32_t b = vertex_count(*mesh);
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      mesh->positions.push_back(corner + edge_u * (static_cast<double>(i) / nu) +
                                edge_v * (static_cast<double>(j) / nv));
    }
  }
  std::vector<uint16_t> cell_materials;
  auto at = [&](int i, int j) { return b + static_cast<uint32_t>(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      mesh->triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh->triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      const uint16_t m = ((i + j) % 2 == 0) ? material_a : material_b;
      cell_materials.push_back(m);
      cell_materials.push_back(m);
    }
  }
  mesh->material_of_triangle.resize(first_tri, 0);
  mesh->material_of_triangle.insert(mesh->material_of_triangle.end(), cell_materials.begin(),
                                    cell_materials.end());
}

Aabb triangle_bounds(const TriangleMesh& mesh) {
  Aabb box;
  for (const auto& t : mesh.triangles) {
    for (uint32_t v : t) {
      if (v < mesh.positions.size()) box.extend(mesh.positions[v]);
    }
  }
  return box;
}

}  // namespace ibrac
