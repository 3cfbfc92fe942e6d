// The mesh reader's child process: a reply comes back whole and checked; a child that
// crashes, hangs, overruns its memory or sends a malformed reply gives one error line naming
// the file, and this process goes on. Also the formats beyond the five tested ones (Collada).
#include "mesh/isolated_reader.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "mesh/mesh_loader.h"

namespace ibrac {
namespace {

TriangleMesh two_triangles() {
  TriangleMesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0.5)};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  m.material_of_triangle = {0, 1};
  m.materials = {Material{}, Material{Vec3(0.1, 0.2, 0.3), 0.4, 12, 0.5}};
  return m;
}

void expect_one_line_error(const StatusOr<TriangleMesh>& r, StatusCode code,
                           const std::string& needle) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), code) << r.status().message();
  EXPECT_TRUE(r.status().message().starts_with("f.obj: ")) << r.status().message();
  EXPECT_NE(r.status().message().find(needle), std::string::npos) << r.status().message();
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
}

MeshReaderLimits quick() {
  MeshReaderLimits l;
  l.wall_seconds = 20;
  return l;
}

TEST(IsolatedReader, ReplyComesBackWhole) {
  const TriangleMesh want = two_triangles();
  StatusOr<TriangleMesh> r = run_mesh_reader_isolated("f.obj", quick(), [&] { return want; });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->positions, want.positions);
  EXPECT_EQ(r->triangles, want.triangles);
  EXPECT_EQ(r->material_of_triangle, want.material_of_triangle);
  ASSERT_EQ(r->materials.size(), 2u);
  EXPECT_EQ(r->materials[1].albedo, want.materials[1].albedo);
  EXPECT_EQ(r->materials[1].mirror, 0.5);
}

TEST(IsolatedReader, ErrorsComeBackAsTheyWere) {
  StatusOr<TriangleMesh> r = run_mesh_reader_isolated(
      "f.obj", quick(), [] { return StatusOr<TriangleMesh>(not_found("f.obj: no such file")); });
  expect_one_line_error(r, StatusCode::kNotFound, "no such file");
}

TEST(IsolatedReader, ACrashIsAnError) {
  StatusOr<TriangleMesh> r =
      run_mesh_reader_isolated("f.obj", quick(), []() -> StatusOr<TriangleMesh> {
        ::raise(SIGSEGV);
        return TriangleMesh{};
      });
  // Under AddressSanitizer its SEGV handler reports and exits 1 instead.
  expect_one_line_error(r, StatusCode::kCorrupt, "crashed (");
  r = run_mesh_reader_isolated("f.obj", quick(), []() -> StatusOr<TriangleMesh> { std::abort(); });
  expect_one_line_error(r, StatusCode::kCorrupt, "crashed (signal 6 SIGABRT)");
}

TEST(IsolatedReader, AHangIsStoppedAtTheDeadline) {
  MeshReaderLimits l;
  l.wall_seconds = 1;
  StatusOr<TriangleMesh> r = run_mesh_reader_isolated("f.obj", l, []() -> StatusOr<TriangleMesh> {
    for (;;) ::pause();
  });
  expect_one_line_error(r, StatusCode::kLimit, "took more than 1 s and was stopped");
}

TEST(IsolatedReader, CpuTimeIsLimited) {
  MeshReaderLimits l;
  l.cpu_seconds = 1;
  StatusOr<TriangleMesh> r = run_mesh_reader_isolated("f.obj", l, []() -> StatusOr<TriangleMesh> {
    volatile uint64_t x = 0;
    for (;;) x = x + 1;
  });
  expect_one_line_error(r, StatusCode::kLimit, "more than 1 s of CPU time");
}

#if !defined(__SANITIZE_ADDRESS__)
TEST(IsolatedReader, MemoryIsLimited) {
  MeshReaderLimits l = quick();
  l.memory_bytes = uint64_t{512} << 20;
  StatusOr<TriangleMesh> r = run_mesh_reader_isolated("f.obj", l, []() -> StatusOr<TriangleMesh> {
    std::vector<char> big(size_t{1} << 30, 1);
    TriangleMesh m = two_triangles();
    m.positions[0].x = big[12345];
    return m;
  });
  expect_one_line_error(r, StatusCode::kLimit, "more than the mesh reader's 512 MiB memory limit");
}
#endif

TEST(IsolatedReader, MalformedRepliesAreRefused) {
  auto raw = [](std::vector<uint8_t> bytes) {
    return run_mesh_reader_isolated_raw("f.obj", quick(), [bytes](int fd) {
      [[maybe_unused]] ssize_t w = ::write(fd, bytes.data(), bytes.size());
    });
  };
  expect_one_line_error(raw({}), StatusCode::kCorrupt, "ended before its header");
  expect_one_line_error(raw(std::vector<uint8_t>(48, 0x41)), StatusCode::kCorrupt,
                        "does not start with the reply header");
  // A header claiming 2^40 triangles: refused from the counts, before any allocation.
  std::vector<uint8_t> h(48, 0);
  const uint32_t head[2] = {0x524d4249, 1};
  std::memcpy(h.data(), head, 8);
  const uint64_t counts[4] = {3, uint64_t{1} << 40, 0, 0};
  std::memcpy(h.data() + 16, counts, sizeof counts);
  expect_one_line_error(raw(h), StatusCode::kCorrupt, "beyond the loader's limits");
  // Plausible counts, then nothing.
  const uint64_t small[4] = {3, 1, 0, 0};
  std::memcpy(h.data() + 16, small, sizeof small);
  expect_one_line_error(raw(h), StatusCode::kCorrupt, "ended before its vertices");
  // A triangle pointing past the vertices.
  std::vector<uint8_t> bad = h;
  const double xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t tri[3] = {0, 1, 7};
  bad.insert(bad.end(), reinterpret_cast<const uint8_t*>(xyz),
             reinterpret_cast<const uint8_t*>(xyz) + sizeof xyz);
  bad.insert(bad.end(), reinterpret_cast<const uint8_t*>(tri),
             reinterpret_cast<const uint8_t*>(tri) + sizeof tri);
  expect_one_line_error(raw(bad), StatusCode::kCorrupt, "a triangle beyond its vertices");
}

// This process goes on: a crash of the child during a read of a real file is only an error,
// and the next file reads.
TEST(IsolatedReader, ReadsFilesAndFormatsBeyondTheTestedFive) {
  const std::string dir = ::testing::TempDir() + "/ibrac_isolated_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string dae = dir + "/tri.dae";
  std::ofstream(dae) << R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node><instance_geometry url="#g"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
  EXPECT_TRUE(is_mesh_file(dae));
  EXPECT_TRUE(is_mesh_file(dir + "/x.FBX"));
  EXPECT_TRUE(is_mesh_file(dir + "/x.3ds.gz"));
  EXPECT_FALSE(is_mesh_file(dir + "/x.nope"));
  StatusOr<TriangleMesh> r = read_mesh_file(dae);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->triangles.size(), 1u);
  EXPECT_EQ(r->positions.size(), 3u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ibrac
