// Fuzz target: mesh files (mesh/mesh_loader.h): the gzip reader (fileio/file_reader.h), the
// scene-graph walk that collects and welds triangles, and the placement on the ground. Assimp
// parses the formats; it is not ours, so this target is about what we do around it.
//
// Last input byte: bits 0..1 the format (.obj, .ply, .stl, .off); bit 2 gzips the input and
// loads FILE.EXT.gz; bit 3 (with bit 2) writes the input as it is to FILE.EXT.gz instead, so
// that read_gzip_file meets damaged gzip (and runs with a small limit, to reach its limit path).
// A mesh that loads must have finite positions and in-range indices, and after place_on_ground
// its largest side must be 2 with its lowest point at y = 0.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "fileio/file_reader.h"
#include "fuzz_support.h"
#include "mesh/mesh_loader.h"

using namespace ibrac;

namespace {

void expect_valid_mesh(const TriangleMesh& m) {
  for (const Vec3& p : m.positions)
    IBRAC_FUZZ_EXPECT(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z),
                      "a non-finite position");
  for (const auto& t : m.triangles)
    for (uint32_t v : t) IBRAC_FUZZ_EXPECT(v < m.positions.size(), "index %u out of range", v);
  IBRAC_FUZZ_EXPECT(
      m.material_of_triangle.empty() || m.material_of_triangle.size() == m.triangles.size(),
      "material list does not match the triangles");
  for (uint16_t k : m.material_of_triangle)
    IBRAC_FUZZ_EXPECT(k < std::max<size_t>(1, m.materials.size()), "material %u out of range", k);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  static const char* const kExt[4] = {".obj", ".ply", ".stl", ".off"};
  std::string name = std::string("in") + kExt[options & 3];
  std::string path;
  if (options & 4) {
    name += ".gz";
    if (options & 8) {
      path = fuzz::write_temp_file(name, in.span());
      const StatusOr<std::vector<uint8_t>> small = read_gzip_file(path, 4096);
      fuzz::expect_names_file(small.status(), path);
      if (small.ok()) IBRAC_FUZZ_EXPECT(small->size() <= 4096, "inflated past the limit");
    } else {
      path = fuzz::write_temp_file(name, gzip_bytes(in.data(), in.size()));
      const StatusOr<std::vector<uint8_t>> back = read_gzip_file(path, kMaxInflatedBytes);
      IBRAC_FUZZ_EXPECT(back.ok(), "gzip round trip failed: %s", back.status().message().c_str());
      IBRAC_FUZZ_EXPECT(
          back->size() == in.size() && std::memcmp(back->data(), in.data(), in.size()) == 0,
          "gzip round trip gave %zu bytes for %zu", back->size(), in.size());
    }
  } else {
    path = fuzz::write_temp_file(name, in.span());
  }
  StatusOr<TriangleMesh> mesh = read_mesh_file_in_process(path);
  fuzz::expect_names_file(mesh.status(), path);
  if (!mesh.ok()) return 0;
  IBRAC_FUZZ_EXPECT(!mesh->triangles.empty(), "a mesh that loads without triangles");
  expect_valid_mesh(*mesh);
  place_on_ground(&*mesh);
  expect_valid_mesh(*mesh);
  const Aabb box = triangle_bounds(*mesh);
  const Vec3 e = box.extent();
  const double largest = std::max({e.x, e.y, e.z});
  IBRAC_FUZZ_EXPECT(std::fabs(largest - 2.0) < 1e-9 || largest == 0,
                    "placed mesh's largest side is %.17g", largest);
  IBRAC_FUZZ_EXPECT(std::fabs(box.lo.y) < 1e-9, "placed mesh's lowest point is at y = %.17g",
                    box.lo.y);
  add_ground_plane(&*mesh);
  expect_valid_mesh(*mesh);
  return 0;
}
