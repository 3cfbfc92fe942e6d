// Mesh files: tiny files of every format, written here, read back; broken files fail with a
// one-line message naming the file.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "fileio/file_reader.h"
#include "mesh/mesh_loader.h"
#include "mesh/mesh_scene.h"

namespace ibrac {
namespace {

namespace fs = std::filesystem;

class MeshLoaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("ibrac_mesh_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& bytes) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return path;
  }
  std::string write_gz(const std::string& name, const std::string& bytes) {
    const std::vector<uint8_t> packed =
        gzip_bytes(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    return write(name, std::string(packed.begin(), packed.end()));
  }

  fs::path dir_;
};

// A tetrahedron with vertices (0,0,0) (1,0,0) (0,1,0) (0,0,1), outward faces.
const float kTetra[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const int kTetraFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

std::string tetra_obj() {
  std::string s = "# tetrahedron\n";
  for (auto& v : kTetra)
    s += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) +
         "\n";
  for (auto& f : kTetraFaces)
    s += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " +
         std::to_string(f[2] + 1) + "\n";
  return s;
}

std::string tetra_ply() {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
  for (auto& v : kTetra)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (auto& f : kTetraFaces)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  return s;
}

std::string tetra_binary_stl(uint32_t claimed_facets = 4) {
  std::string s(80, ' ');
  s.replace(0, 12, "binary tetra");
  s.append(reinterpret_cast<const char*>(&claimed_facets), 4);
  for (auto& f : kTetraFaces) {
    float record[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) record[3 + 3 * k + a] = kTetra[f[k]][a];
    s.append(reinterpret_cast<const char*>(record), sizeof record);
    s.append(2, '\0');
  }
  return s;
}

std::string tetra_ascii_stl() {
  std::string s = "solid tetra\n";
  for (auto& f : kTetraFaces) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k)
      s += "   vertex " + std::to_string(kTetra[f[k]][0]) + " " + std::to_string(kTetra[f[k]][1]) +
           " " + std::to_string(kTetra[f[k]][2]) + "\n";
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid tetra\n";
}

void expect_tetra(const StatusOr<TriangleMesh>& mesh) {
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  EXPECT_EQ(mesh->positions.size(), 4u);  // corners joined
  EXPECT_EQ(mesh->triangles.size(), 4u);
  const Aabb box = triangle_bounds(mesh.value());
  EXPECT_EQ(box.lo.x, 0.0);
  EXPECT_EQ(box.hi.y, 1.0);
  EXPECT_EQ(box.hi.z, 1.0);
}

void expect_error_naming(const Status& status, const std::string& path) {
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
  EXPECT_EQ(status.message().find('\n'), std::string::npos) << status.message();
}

TEST_F(MeshLoaderTest, ReadsObj) {
  expect_tetra(read_mesh_file(write("t.obj", tetra_obj())));
}
TEST_F(MeshLoaderTest, ReadsPly) {
  expect_tetra(read_mesh_file(write("t.ply", tetra_ply())));
}
TEST_F(MeshLoaderTest, ReadsBinaryStl) {
  expect_tetra(read_mesh_file(write("t.stl", tetra_binary_stl())));
}
TEST_F(MeshLoaderTest, ReadsAsciiStl) {
  expect_tetra(read_mesh_file(write("t.STL", tetra_ascii_stl())));
}
TEST_F(MeshLoaderTest, ReadsGzippedObjAndPly) {
  expect_tetra(read_mesh_file(write_gz("t.obj.gz", tetra_obj())));
  expect_tetra(read_mesh_file(write_gz("t.ply.gz", tetra_ply())));
}

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 2]);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

// glTF: the node hierarchy's transforms apply (parent translation, child translation * scale).
TEST_F(MeshLoaderTest, ReadsGltfWithNodeTransforms) {
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t indices[4] = {0, 1, 2, 0};  // the last entry pads to 4 bytes
  std::string buffer(reinterpret_cast<const char*>(positions), sizeof positions);
  buffer.append(reinterpret_cast<const char*>(indices), sizeof indices);
  const std::string gltf = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
    "nodes":[{"children":[1],"translation":[0,5,0]},
             {"mesh":0,"translation":[10,0,0],"scale":[2,2,2]}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
    "buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" +
                           base64(buffer) + R"("}],
    "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},
                   {"buffer":0,"byteOffset":36,"byteLength":6}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                  "min":[0,0,0],"max":[1,1,0]},
                 {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
  auto mesh = read_mesh_file(write("t.gltf", gltf));
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  ASSERT_EQ(mesh->triangles.size(), 1u);
  const Aabb box = triangle_bounds(mesh.value());
  EXPECT_NEAR(box.lo.x, 10, 1e-9);
  EXPECT_NEAR(box.hi.x, 12, 1e-9);
  EXPECT_NEAR(box.lo.y, 5, 1e-9);
  EXPECT_NEAR(box.hi.y, 7, 1e-9);
}

TEST_F(MeshLoaderTest, TriangulatesPolygons) {
  auto mesh = read_mesh_file(write("q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"));
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  EXPECT_EQ(mesh->triangles.size(), 2u);
}

TEST_F(MeshLoaderTest, PlacesModelOnGroundWithLargestSideTwo) {
  // A box 4 x 1 x 2 away from the origin.
  std::string obj = "v 10 5 -3\nv 14 5 -3\nv 14 6 -3\nv 10 6 -1\nf 1 2 3\nf 1 3 4\n";
  auto scene = load_mesh_file_scene(write("b.obj", obj));
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  TriangleMesh model = scene->mesh;
  model.triangles.resize(2);
  const Aabb box = triangle_bounds(model);
  EXPECT_NEAR(box.lo.x, -1.0, 1e-12);
  EXPECT_NEAR(box.hi.x, 1.0, 1e-12);
  EXPECT_NEAR(box.lo.y, 0.0, 1e-12);
  EXPECT_NEAR(box.hi.y, 0.5, 1e-12);
  EXPECT_NEAR(box.lo.z + box.hi.z, 0.0, 1e-12);
  // The ground plane lies just under the model and reaches beyond it.
  const Aabb all = triangle_bounds(scene->mesh);
  EXPECT_LT(all.lo.y, 0.0);
  EXPECT_GT(all.lo.y, -0.01);
  EXPECT_LT(all.lo.x, -2.0);
  EXPECT_GT(all.hi.z, 2.0);
  EXPECT_LT(all.radius(), 5.0);
  EXPECT_EQ(scene->mesh.material_of_triangle.size(), scene->mesh.triangles.size());
}

TEST_F(MeshLoaderTest, LoadMeshSceneBuildsARenderer) {
  auto r = load_mesh_scene(write("t.obj", tetra_obj()), MeshSettings{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Aabb b = r.value()->bounds();
  EXPECT_LE(b.lo.y, 0.0);
  EXPECT_GE(b.hi.y, 2.0 - 1e-6);
  const Camera cam = look_at(Vec3(0, 1.5, 6), Vec3(0, 0.5, 0), Vec3(0, 1, 0), 60, 32, 32);
  EXPECT_LT(r.value()->render_pixel(cam, 16, 16).depth, 10.0f);
}

// The default camera frames a file's part, not its floor (2.2 times the part's footprint,
// which framed whole left a tall part small); the built-in scene is framed with its floor.
TEST_F(MeshLoaderTest, FramingBoundsAreThePartWithoutItsFloor) {
  auto r = load_mesh_scene(write("frame.obj", tetra_obj()), MeshSettings{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Aabb all = r.value()->bounds(), part = r.value()->framing_bounds();
  EXPECT_GT(all.radius(), 1.5 * part.radius());   // the floor reaches far beyond the part
  EXPECT_NEAR(part.lo.y, 0.0, 1e-9);              // the part rests on y = 0
  EXPECT_NEAR(part.hi.y - part.lo.y, 2.0, 1e-6);  // and its largest side is 2
  for (int a = 0; a < 3; ++a) {
    EXPECT_GE(part.lo[a], all.lo[a]);
    EXPECT_LE(part.hi[a], all.hi[a]);
  }
  // A clipped part is framed as the whole part (the clip may change; the view should not).
  ClipSettings clip;
  clip.box = true;
  clip.box_hi = Vec3(1, 0.5, 1);
  auto clipped = r.value()->with_clip(clip);
  ASSERT_TRUE(clipped.ok()) << clipped.status().message();
  EXPECT_EQ(clipped.value()->framing_bounds().lo, part.lo);
  EXPECT_EQ(clipped.value()->framing_bounds().hi, part.hi);
  MeshSettings no_floor;
  no_floor.floor = false;
  auto bare = load_mesh_scene(write("bare.obj", tetra_obj()), no_floor);
  ASSERT_TRUE(bare.ok());
  EXPECT_EQ(bare.value()->framing_bounds().hi, bare.value()->bounds().hi);
  const auto builtin = make_builtin_mesh(MeshSettings{});
  EXPECT_EQ(builtin->framing_bounds().lo, builtin->bounds().lo);
  EXPECT_EQ(builtin->framing_bounds().hi, builtin->bounds().hi);
}

TEST_F(MeshLoaderTest, BrokenFilesFailNamingTheFile) {
  const std::string missing = (dir_ / "missing.obj").string();
  expect_error_naming(read_mesh_file(missing).status(), missing);
  EXPECT_EQ(read_mesh_file(missing).status().code(), StatusCode::kNotFound);

  const std::string empty = write("empty.obj", "");
  expect_error_naming(read_mesh_file(empty).status(), empty);

  const std::string no_faces = write("points.obj", "v 0 0 0\nv 1 0 0\n");
  expect_error_naming(read_mesh_file(no_faces).status(), no_faces);

  std::string stl = tetra_binary_stl(1000);
  const std::string truncated = write("truncated.stl", stl);
  expect_error_naming(read_mesh_file(truncated).status(), truncated);

  std::string garbage_bytes(3000, '\0');
  for (size_t i = 0; i < garbage_bytes.size(); ++i)
    garbage_bytes[i] = static_cast<char>((i * 7919u + 13u) % 251u);
  const std::string garbage = write("garbage.ply", garbage_bytes);
  expect_error_naming(read_mesh_file(garbage).status(), garbage);

  const std::string unknown = write("model.xyz", tetra_obj());
  expect_error_naming(read_mesh_file(unknown).status(), unknown);
  EXPECT_EQ(read_mesh_file(unknown).status().code(), StatusCode::kUnsupported);

  const std::string nan = write("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n");
  expect_error_naming(read_mesh_file(nan).status(), nan);
  EXPECT_NE(read_mesh_file(nan).status().message().find("non-finite"), std::string::npos);
  const std::string inf = write("inf.obj", "v 0 0 0\nv 1 0 0\nv 1e999 1 0\nf 1 2 3\n");
  expect_error_naming(read_mesh_file(inf).status(), inf);

  const std::string bad_gz = write("bad.obj.gz", "\x1f\x8b\x08\x00 this is not deflate data");
  expect_error_naming(read_mesh_file(bad_gz).status(), bad_gz);
  const std::string plain_as_gz = write("plain.obj.gz", tetra_obj());
  expect_error_naming(read_mesh_file(plain_as_gz).status(), plain_as_gz);

  expect_error_naming(load_mesh_scene(empty, MeshSettings{}).status(), empty);
}

// An OFF file without its "OFF" line: assimp reads the counts after spaces and comments, from
// where the optional prefix letters end, so "4" is the homogeneous prefix and "3" the vertex
// count; the face count that follows claims 298,954,296 faces (4.6 GB in assimp for 42 bytes).
TEST_F(MeshLoaderTest, OffCountsAreReadWhereAssimpReadsThem) {
  const std::string off = write("no_magic.off", "# # comment\n  4  3\n\n#x\n8888888888\n\n1 z\n");
  const Status s = read_mesh_file(off).status();
  expect_error_naming(s, off);
  EXPECT_EQ(s.code(), StatusCode::kLimit) << s.message();
  EXPECT_NE(s.message().find("OFF header claims 298954296 elements"), std::string::npos)
      << s.message();
}

// assimp 5.2's PLY reader loops forever on these headers (the fuzzer's find, fuzz/README.md):
// they are refused before assimp sees them, in the process that reads, in well under a second.
TEST_F(MeshLoaderTest, PlyHeadersAssimpLoopsOnAreRefused) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n";
  const std::string no_line_end = write("no_line_end.ply", head + "element face 5\nend_header");
  const Status a = read_mesh_file_in_process(no_line_end).status();
  expect_error_naming(a, no_line_end);
  EXPECT_NE(a.message().find("end_header line (line 6) has no line end"), std::string::npos)
      << a.message();
  const std::string misspelt = write("misspelt.ply", head + "elemef ntace 5\nend_header\n");
  const Status b = read_mesh_file_in_process(misspelt).status();
  expect_error_naming(b, misspelt);
  EXPECT_NE(b.message().find("line 5 starts with none of"), std::string::npos) << b.message();
  // The same header ended as the format ends it parses (and has no faces, so fails later).
  const std::string ended = write("ended.ply", head + "end_header\n0 0 0 0\n");
  EXPECT_EQ(read_mesh_file_in_process(ended).status().message().find("PLY header"),
            std::string::npos);
}

}  // namespace
}  // namespace ibrac
