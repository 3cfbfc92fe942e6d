// Formats by their bytes (file_format.h): each magic, the ones that need the size, gzip, and
// look-alikes that must not be taken for a format.
#include "fileio/file_format.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fileio/file_reader.h"

namespace ibrac {
namespace {

using Bytes = std::vector<uint8_t>;

Bytes text(const std::string& s) {
  return Bytes(s.begin(), s.end());
}

void put32(Bytes* b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

Bytes nifti1_header() {
  Bytes b(352, 0);
  put32(&b, 0, 348);
  std::memcpy(b.data() + 344, "n+1", 4);
  return b;
}

TEST(FileFormat, MagicBytes) {
  EXPECT_EQ(format_of_bytes(nifti1_header(), 0), FileFormat::kNifti1);
  Bytes two(544, 0);
  put32(&two, 0, 540);
  std::memcpy(two.data() + 4, "n+2", 4);
  EXPECT_EQ(format_of_bytes(two, 0), FileFormat::kNifti2);
  Bytes size_only = nifti1_header();
  size_only[344] = 'x';  // 348 alone is four bytes any file may start with
  EXPECT_EQ(format_of_bytes(size_only, 0), FileFormat::kUnknown);
  EXPECT_EQ(format_of_bytes(text("NRRD0004\ntype: float\n"), 0), FileFormat::kNrrd);
  EXPECT_EQ(format_of_bytes(text("ply\nformat ascii 1.0\n"), 0), FileFormat::kPly);
  EXPECT_EQ(format_of_bytes(text("ply\r\nformat ascii 1.0\r\n"), 0), FileFormat::kPly);
  EXPECT_EQ(format_of_bytes(text("glTF\x02"), 0), FileFormat::kGlb);
  EXPECT_EQ(format_of_bytes(text("OFF\n3 1 0\n"), 0), FileFormat::kOff);
  EXPECT_EQ(format_of_bytes(text("solid part\n facet normal 0 0 1\n"), 0), FileFormat::kStlAscii);
  EXPECT_EQ(format_of_bytes(text("  {\"asset\": {\"version\": \"2.0\"}}"), 0), FileFormat::kGltf);
  // Formats without magic stay unknown: OBJ, a JSON file that is no glTF, text.
  EXPECT_EQ(format_of_bytes(text("v 0 0 0\nv 1 0 0\nf 1 2 3\n"), 0), FileFormat::kUnknown);
  EXPECT_EQ(format_of_bytes(text("{\"keyframes\": []}"), 0), FileFormat::kUnknown);
  EXPECT_EQ(format_of_bytes(text("plywood"), 0), FileFormat::kUnknown);
  EXPECT_EQ(format_of_bytes({}, 0), FileFormat::kUnknown);
}

TEST(FileFormat, BinaryStlAndDenByTheirSize) {
  // A binary STL whose header starts with "solid", as many exporters write it.
  Bytes stl(84 + 2 * 50, 0);
  std::memcpy(stl.data(), "solid exported", 14);
  put32(&stl, 80, 2);
  EXPECT_EQ(format_of_bytes(stl, stl.size()), FileFormat::kStlBinary);
  EXPECT_NE(format_of_bytes(stl, stl.size() + 1), FileFormat::kStlBinary);
  // VolPack .den: version 1, map_len 2x3x4 = 24 = map_length, 24 voxels after the header.
  Bytes den(62 + 24, 0);
  den[0] = 1;
  den[2 + 48] = 2, den[2 + 50] = 3, den[2 + 52] = 4;
  put32(&den, 58, 24);
  EXPECT_EQ(format_of_bytes(den, den.size()), FileFormat::kDen);
  EXPECT_EQ(format_of_bytes(den, den.size() + 1), FileFormat::kUnknown);
  EXPECT_EQ(format_of_bytes(den, 0), FileFormat::kUnknown);  // size unknown: no guess
}

TEST(FileFormat, SniffLooksInsideGzip) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/ibrac_sniff_" + std::to_string(::getpid()) + ".obj";
  const Bytes header = nifti1_header();
  const Bytes gz = gzip_bytes(header.data(), header.size());
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(gz.data()), static_cast<std::streamsize>(gz.size()));
  auto sniffed = sniff_file(path);
  ASSERT_TRUE(sniffed.ok()) << sniffed.status().message();
  EXPECT_TRUE(sniffed->gzipped);
  EXPECT_EQ(sniffed->format, FileFormat::kNifti1);
  EXPECT_EQ(describe(*sniffed), "gzip-compressed NIfTI-1");
  // Damaged gzip: unknown inside, the loader reports the damage.
  std::ofstream(path, std::ios::binary).write("\x1f\x8b garbage", 10);
  sniffed = sniff_file(path);
  ASSERT_TRUE(sniffed.ok());
  EXPECT_TRUE(sniffed->gzipped);
  EXPECT_EQ(sniffed->format, FileFormat::kUnknown);
  std::filesystem::remove(path);
  EXPECT_EQ(sniff_file(path).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace ibrac
