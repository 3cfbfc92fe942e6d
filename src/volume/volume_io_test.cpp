#include "volume/volume_io.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fileio/file_reader.h"
#include "volume/volume_scene.h"

namespace ibrac {
namespace {

using Bytes = std::vector<uint8_t>;

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / ("ibrac_volume_" + name)).string();
}

std::string write_file(const std::string& name, const Bytes& bytes) {
  const std::string path = temp_path(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  return path;
}

Bytes gzipped(const Bytes& in) {
  return gzip_bytes(in.data(), in.size());
}

std::string write_gz(const std::string& name, const Bytes& bytes) {
  return write_file(name, gzipped(bytes));
}

template <typename T>
void put(Bytes* b, size_t at, T v, bool big = false) {
  uint8_t raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  if (big != (std::endian::native == std::endian::big)) std::reverse(raw, raw + sizeof(T));
  if (b->size() < at + sizeof(T)) b->resize(at + sizeof(T));
  std::memcpy(b->data() + at, raw, sizeof(T));
}

template <typename T>
Bytes samples(const std::vector<T>& v, bool big = false) {
  Bytes b;
  for (size_t i = 0; i < v.size(); ++i) put(&b, i * sizeof(T), v[i], big);
  return b;
}

void expect_error(const StatusOr<VolumeData>& r, StatusCode code, const std::string& name,
                  const std::string& needle) {
  ASSERT_FALSE(r.ok()) << name;
  EXPECT_EQ(r.status().code(), code) << r.status().message();
  EXPECT_NE(r.status().message().find(name), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find(needle), std::string::npos) << r.status().message();
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos) << r.status().message();
}

// --- VolPack .den ---

Bytes den_file(int x, int y, int z, int32_t map_length, size_t payload, bool big = false) {
  Bytes b(62, 0);
  put<int16_t>(&b, 0, 1, big);
  for (int i = 0; i < 3; ++i) {
    const int16_t len[3] = {static_cast<int16_t>(x), static_cast<int16_t>(y),
                            static_cast<int16_t>(z)};
    put<int16_t>(&b, 2 + 2 * (6 + i), len[i], big);   // orig_len
    put<int16_t>(&b, 2 + 2 * (15 + i), len[i], big);  // extr_len
    put<int16_t>(&b, 2 + 2 * (24 + i), len[i], big);  // map_len
  }
  put<int32_t>(&b, 58, map_length, big);
  for (size_t i = 0; i < payload; ++i) b.push_back(static_cast<uint8_t>(i * 10));
  return b;
}

TEST(VolumeIo, LoadsDen) {
  for (const bool big : {false, true}) {
    const std::string path = write_file("ok.den", den_file(4, 3, 2, 24, 24, big));
    StatusOr<VolumeData> v = load_den(path);
    ASSERT_TRUE(v.ok()) << v.status().message();
    EXPECT_EQ(v->grid.dims[0], 4);
    EXPECT_EQ(v->grid.dims[1], 3);
    EXPECT_EQ(v->grid.dims[2], 2);
    ASSERT_EQ(v->grid.values.size(), 24u);
    EXPECT_FLOAT_EQ(v->grid.values[5], 50.0f / 255.0f);
    EXPECT_EQ(v->sample_type, "uint8");
    // brainsmall.den's axes: x front to back, y top to bottom, z across.
    EXPECT_EQ(v->orientation.axis[1], 1);
    EXPECT_TRUE(v->orientation.flip[1]);
    EXPECT_EQ(v->orientation.axis[2], 0);
    EXPECT_TRUE(v->orientation.flip[2]);
  }
}

TEST(VolumeIo, RejectsBrokenDen) {
  expect_error(load_den(write_file("trunc.den", den_file(128, 128, 84, 1376256, 1000))),
               StatusCode::kCorrupt, "trunc.den",
               "header claims 128x128x84 = 1376256 voxels but the file holds 1000 bytes after "
               "the header");
  expect_error(load_den(write_file("len.den", den_file(4, 3, 2, 25, 24))), StatusCode::kCorrupt,
               "len.den", "map_length is 25");
  expect_error(load_den(write_file("zero.den", den_file(4, 0, 2, 0, 0))), StatusCode::kCorrupt,
               "zero.den", "4x0x2");
  expect_error(load_den(write_file("neg.den", den_file(4, -3, 2, -24, 0))), StatusCode::kCorrupt,
               "neg.den", "4x-3x2");
  // 30000^3 voxels from a 62-byte file: refused before anything is allocated.
  expect_error(load_den(write_file("huge.den", den_file(30000, 30000, 30000, 0, 0))),
               StatusCode::kLimit, "huge.den", "more than the limit");
  Bytes bad = den_file(4, 3, 2, 24, 24);
  bad[0] = 7;
  expect_error(load_den(write_file("magic.den", bad)), StatusCode::kCorrupt, "magic.den",
               "not a VolPack .den file");
  expect_error(load_den(write_file("short.den", Bytes(30, 0))), StatusCode::kCorrupt, "short.den",
               "less than the 62-byte");
  expect_error(load_den(temp_path("missing.den")), StatusCode::kNotFound, "missing.den",
               "no such file");
}

// --- raw ---

RawVolumeOptions raw_options(int x, int y, int z, RawType t, bool big) {
  RawVolumeOptions o;
  o.given = true;
  o.dims[0] = x;
  o.dims[1] = y;
  o.dims[2] = z;
  o.type = t;
  o.big_endian = big;
  return o;
}

TEST(VolumeIo, LoadsRawOfEveryTypeAndByteOrder) {
  std::vector<uint16_t> u16;
  std::vector<float> f32;
  Bytes u8;
  for (int i = 0; i < 24; ++i) {
    u16.push_back(static_cast<uint16_t>(1000 + 10 * i));
    f32.push_back(-1.0f + 0.5f * i);
    u8.push_back(static_cast<uint8_t>(i * 10));
  }
  for (const bool big : {false, true}) {
    StatusOr<VolumeData> a = load_raw(write_file("u16.raw", samples(u16, big)),
                                      raw_options(4, 3, 2, RawType::kUint16, big));
    ASSERT_TRUE(a.ok()) << a.status().message();
    StatusOr<VolumeData> b = load_raw(write_file("f32.raw", samples(f32, big)),
                                      raw_options(4, 3, 2, RawType::kFloat32, big));
    ASSERT_TRUE(b.ok()) << b.status().message();
    for (int i = 0; i < 24; ++i) {
      EXPECT_NEAR(a->grid.values[i], i / 23.0, 1e-6) << "uint16 big=" << big;
      EXPECT_NEAR(b->grid.values[i], i / 23.0, 1e-6) << "float32 big=" << big;
    }
    EXPECT_EQ(a->sample_type, "uint16");
  }
  StatusOr<VolumeData> c =
      load_raw(write_file("u8.raw", u8), raw_options(4, 3, 2, RawType::kUint8, false));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_FLOAT_EQ(c->grid.values[23], 230.0f / 255.0f);
  StatusOr<VolumeData> gz =
      load_raw(write_gz("u8.raw.gz", u8), raw_options(4, 3, 2, RawType::kUint8, false));
  ASSERT_TRUE(gz.ok()) << gz.status().message();
  EXPECT_EQ(gz->grid.values, c->grid.values);
  // NaN counts as the minimum.
  f32[3] = std::nanf("");
  StatusOr<VolumeData> n =
      load_raw(write_file("nan.raw", samples(f32)), raw_options(4, 3, 2, RawType::kFloat32, false));
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->grid.values[3], 0.0f);
}

TEST(VolumeIo, RejectsBrokenRaw) {
  const Bytes b(47, 1);
  expect_error(load_raw(write_file("short.raw", b), raw_options(4, 3, 2, RawType::kUint16, false)),
               StatusCode::kCorrupt, "short.raw", "needs 48 bytes but the file holds 47");
  expect_error(load_raw(write_gz("short.raw.gz", b), raw_options(4, 3, 2, RawType::kUint16, false)),
               StatusCode::kCorrupt, "short.raw.gz", "decompresses to 47");
  expect_error(load_raw(write_gz("long.raw.gz", Bytes(49, 1)),
                        raw_options(4, 3, 2, RawType::kUint16, false)),
               StatusCode::kCorrupt, "long.raw.gz", "decompresses to more");
  expect_error(load_raw(write_file("zero.raw", b), raw_options(4, 0, 2, RawType::kUint8, false)),
               StatusCode::kCorrupt, "zero.raw", "4x0x2");
  expect_error(load_raw(write_file("nodims.raw", b), RawVolumeOptions{}),
               StatusCode::kInvalidArgument, "nodims.raw", "raw volume: dims not given");
  Bytes junk = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  expect_error(
      load_raw(write_file("junk.raw.gz", junk), raw_options(4, 3, 2, RawType::kUint8, false)),
      StatusCode::kCorrupt, "junk.raw.gz", "not a gzip file");
}

// --- NIfTI-1 ---

Bytes nifti_file(int x, int y, int z, int16_t datatype, int16_t bitpix, const Bytes& data,
                 float dz = 3.0f) {
  Bytes b(352, 0);
  put<int32_t>(&b, 0, 348);
  const int16_t dim[8] = {
      3, static_cast<int16_t>(x), static_cast<int16_t>(y), static_cast<int16_t>(z), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put<int16_t>(&b, 40 + 2 * i, dim[i]);
  put<int16_t>(&b, 70, datatype);
  put<int16_t>(&b, 72, bitpix);
  const float pixdim[4] = {1, 1, 2, dz};
  for (int i = 0; i < 4; ++i) put<float>(&b, 76 + 4 * i, pixdim[i]);
  put<float>(&b, 108, 352.0f);
  put<float>(&b, 112, 1.0f);
  put<int16_t>(&b, 252, 1);  // qform_code: scanner; identity quaternion
  std::memcpy(b.data() + 344, "n+1\0", 4);
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

TEST(VolumeIo, LoadsNifti) {
  std::vector<int16_t> v;
  for (int i = 0; i < 24; ++i) v.push_back(static_cast<int16_t>(-100 + 20 * i));
  const Bytes file = nifti_file(4, 3, 2, 4, 16, samples(v));
  for (const bool gz : {false, true}) {
    const std::string path = gz ? write_gz("ok.nii.gz", file) : write_file("ok.nii", file);
    StatusOr<VolumeData> r = load_nifti(path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->grid.dims[0], 4);
    EXPECT_EQ(r->grid.dims[2], 2);
    EXPECT_EQ(r->grid.spacing, Vec3(1, 2, 3));
    EXPECT_EQ(r->sample_type, "int16");
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(r->grid.values[i], i / 23.0, 1e-6);
    // Identity qform: i to the right, j to the front, k up. World x is left, y up, z front.
    EXPECT_EQ(r->orientation.axis[0], 0);
    EXPECT_TRUE(r->orientation.flip[0]);
    EXPECT_EQ(r->orientation.axis[1], 2);
    EXPECT_FALSE(r->orientation.flip[1]);
    EXPECT_EQ(r->orientation.axis[2], 1);
    EXPECT_FALSE(r->orientation.flip[2]);
  }
}

// A NIfTI-2 file (540-byte header, 64-bit sizes, double geometry), written here field by field
// as the NIfTI-2 standard lays it out.
Bytes nifti2_file(int64_t x, int64_t y, int64_t z, int16_t datatype, int16_t bitpix,
                  const Bytes& data, int64_t vox_offset = 544) {
  Bytes b(static_cast<size_t>(vox_offset), 0);
  put<int32_t>(&b, 0, 540);
  std::memcpy(b.data() + 4, "n+2\0\r\n\032\n", 8);
  put<int16_t>(&b, 12, datatype);
  put<int16_t>(&b, 14, bitpix);
  const int64_t dim[8] = {3, x, y, z, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put<int64_t>(&b, 16 + 8 * i, dim[i]);
  const double pixdim[4] = {1, 1.5, 2, 3};
  for (int i = 0; i < 4; ++i) put<double>(&b, 104 + 8 * i, pixdim[i]);
  put<int64_t>(&b, 168, vox_offset);
  put<double>(&b, 176, 1.0);  // scl_slope
  put<int32_t>(&b, 344, 1);   // qform_code: scanner; identity quaternion
  b.resize(static_cast<size_t>(vox_offset));
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

TEST(VolumeIo, LoadsNifti2) {
  std::vector<int16_t> v;
  for (int i = 0; i < 24; ++i) v.push_back(static_cast<int16_t>(-100 + 20 * i));
  const Bytes file = nifti2_file(4, 3, 2, 4, 16, samples(v));
  for (const bool gz : {false, true}) {
    const std::string path = gz ? write_gz("ok2.nii.gz", file) : write_file("ok2.nii", file);
    StatusOr<VolumeData> r = load_nifti(path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->format, "nifti-2");
    EXPECT_EQ(r->grid.dims[0], 4);
    EXPECT_EQ(r->grid.dims[1], 3);
    EXPECT_EQ(r->grid.dims[2], 2);
    EXPECT_EQ(r->grid.spacing, Vec3(1.5, 2, 3));
    EXPECT_EQ(r->sample_type, "int16");
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(r->grid.values[i], i / 23.0, 1e-6);
    // The same orientation as the NIfTI-1 file with an identity qform (LoadsNifti).
    EXPECT_EQ(r->orientation.axis[0], 0);
    EXPECT_TRUE(r->orientation.flip[0]);
    EXPECT_EQ(r->orientation.axis[1], 2);
    EXPECT_EQ(r->orientation.axis[2], 1);
    // Through the generic loader, by its bytes.
    StatusOr<VolumeData> g = load_volume_file(path, RawVolumeOptions{});
    ASSERT_TRUE(g.ok()) << g.status().message();
    EXPECT_EQ(g->grid.values, r->grid.values);
  }
  // An sform (a 90-degree turn) wins over the qform.
  Bytes turned = file;
  put<int32_t>(&turned, 348, 1);
  const double rows[3][4] = {{0, -1.5, 0, 0}, {1, 0, 0, 0}, {0, 0, 3, 0}};  // i->+y, j->-x
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put<double>(&turned, 400 + 32 * r + 8 * c, rows[r][c]);
  StatusOr<VolumeData> t = load_nifti(write_file("turned2.nii", turned));
  ASSERT_TRUE(t.ok()) << t.status().message();
  StatusOr<VolumeData> plain = load_nifti(write_file("plain2.nii", file));
  ASSERT_TRUE(plain.ok());
  EXPECT_NE(t->orientation.axis[0], plain->orientation.axis[0]);
}

// Four huge extra dimensions (7-D, 2^31 each): the first volume loads and the count of volumes
// saturates instead of overflowing (found by fuzz_volume_nifti, corpus bug-nifti2_volume_count).
TEST(VolumeIo, Nifti2VolumeCountSaturates) {
  const Bytes data(48, 7);
  Bytes file = nifti2_file(4, 3, 2, 4, 16, data);
  put<int64_t>(&file, 16, 7);
  for (int i = 4; i <= 7; ++i) put<int64_t>(&file, 16 + 8 * i, int64_t{1} << 31);
  StatusOr<VolumeData> r = load_nifti(write_file("count2.nii", file));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(r->format.find("first of 1099511627776 volumes"), std::string::npos) << r->format;
  put<int64_t>(&file, 16 + 8 * 5, 3);  // 2^31 * 3 * 2^31 * 2^31 still saturates
  r = load_nifti(write_file("count3.nii", file));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(r->format.find("first of 1099511627776 volumes"), std::string::npos) << r->format;
  put<int64_t>(&file, 16, 5);  // 2^31 * 3: counted exactly
  r = load_nifti(write_file("count4.nii", file));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(r->format.find("first of 6442450944 volumes"), std::string::npos) << r->format;
}

TEST(VolumeIo, RejectsBrokenNifti2) {
  const Bytes data(48, 7);
  Bytes cut = nifti2_file(4, 3, 2, 4, 16, data);
  cut.resize(cut.size() - 10);
  expect_error(load_nifti(write_file("trunc2.nii", cut)), StatusCode::kCorrupt, "trunc2.nii",
               "header claims 4x3x2 int16 = 48 bytes at offset 544 but the file holds 582 bytes");
  expect_error(load_nifti(write_file("zero2.nii", nifti2_file(4, 0, 2, 4, 16, data))),
               StatusCode::kCorrupt, "zero2.nii", "dim[2] is 0");
  expect_error(load_nifti(write_file("big2.nii", nifti2_file(int64_t{1} << 40, 3, 2, 4, 16, data))),
               StatusCode::kCorrupt, "big2.nii", "dim[1] is 1099511627776");
  expect_error(load_nifti(write_file("huge2.nii", nifti2_file(30000, 30000, 30000, 4, 16, data))),
               StatusCode::kLimit, "huge2.nii", "more than the limit");
  expect_error(load_nifti(write_file("type2.nii", nifti2_file(4, 3, 2, 128, 24, data))),
               StatusCode::kUnsupported, "type2.nii", "datatype 128");
  // The smallest offset, right after the header, is fine.
  EXPECT_TRUE(load_nifti(write_file("off2.nii", nifti2_file(4, 3, 2, 4, 16, data, 540))).ok());
  Bytes off = nifti2_file(4, 3, 2, 4, 16, data);
  put<int64_t>(&off, 168, -5);
  expect_error(load_nifti(write_file("neg2.nii", off)), StatusCode::kCorrupt, "neg2.nii",
               "vox_offset -5");
  Bytes magic = nifti2_file(4, 3, 2, 4, 16, data);
  magic[5] = 'x';
  expect_error(load_nifti(write_file("magic2.nii", magic)), StatusCode::kCorrupt, "magic2.nii",
               "NIfTI-2 magic");
  // Shorter than its 540-byte header.
  expect_error(load_nifti(write_file("short2.nii", Bytes(magic.begin(), magic.begin() + 400))),
               StatusCode::kCorrupt, "short2.nii", "less than the 540-byte NIfTI-2 header");
}

TEST(VolumeIo, RejectsBrokenNifti) {
  const Bytes data(48, 7);
  Bytes file = nifti_file(4, 3, 2, 4, 16, data);
  file.resize(file.size() - 10);
  expect_error(load_nifti(write_file("trunc.nii", file)), StatusCode::kCorrupt, "trunc.nii",
               "header claims 4x3x2 int16 = 48 bytes at offset 352 but the file holds 390 bytes");
  expect_error(load_nifti(write_gz("trunc.nii.gz", file)), StatusCode::kCorrupt, "trunc.nii.gz",
               "decompresses to 390 bytes");
  expect_error(load_nifti(write_file("zero.nii", nifti_file(4, 0, 2, 4, 16, data))),
               StatusCode::kCorrupt, "zero.nii", "dim[2] is 0");
  expect_error(load_nifti(write_file("huge.nii", nifti_file(30000, 30000, 30000, 4, 16, data))),
               StatusCode::kLimit, "huge.nii", "more than the limit");
  expect_error(load_nifti(write_file("type.nii", nifti_file(4, 3, 2, 128, 24, data))),
               StatusCode::kUnsupported, "type.nii", "datatype 128");
  expect_error(load_nifti(write_file("bitpix.nii", nifti_file(4, 3, 2, 4, 8, data))),
               StatusCode::kCorrupt, "bitpix.nii", "bitpix 8");
  Bytes magic = nifti_file(4, 3, 2, 4, 16, data);
  magic[345] = 'x';
  expect_error(load_nifti(write_file("magic.nii", magic)), StatusCode::kCorrupt, "magic.nii",
               "magic");
  Bytes two = nifti_file(4, 3, 2, 4, 16, data);
  put<int32_t>(&two, 0, 540);  // a NIfTI-1 header that claims to be NIfTI-2
  expect_error(load_nifti(write_file("two.nii", two)), StatusCode::kCorrupt, "two.nii",
               "less than the 540-byte NIfTI-2 header");
  two.resize(600);
  expect_error(load_nifti(write_file("two600.nii", two)), StatusCode::kCorrupt, "two600.nii",
               "bad NIfTI-2 magic");
  expect_error(load_nifti(write_file("tiny.nii", Bytes(100, 0))), StatusCode::kCorrupt, "tiny.nii",
               "less than the 348-byte");
}

// --- NRRD ---

Bytes text_bytes(const std::string& s) {
  return Bytes(s.begin(), s.end());
}

TEST(VolumeIo, LoadsNrrd) {
  Bytes data;
  for (int i = 0; i < 24; ++i) data.push_back(static_cast<uint8_t>(i * 10));
  Bytes file = text_bytes(
      "NRRD0004\n# a comment\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n"
      "spacings: 1 1 2.5\n\n");
  file.insert(file.end(), data.begin(), data.end());
  StatusOr<VolumeData> r = load_nrrd(write_file("ok.nrrd", file));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->grid.dims[1], 3);
  EXPECT_EQ(r->grid.spacing, Vec3(1, 1, 2.5));
  EXPECT_FLOAT_EQ(r->grid.values[23], 230.0f / 255.0f);

  // gzip encoding, 16-bit big-endian, with an LPS frame.
  std::vector<uint16_t> v;
  for (int i = 0; i < 24; ++i) v.push_back(static_cast<uint16_t>(500 + i));
  Bytes gz = text_bytes(
      "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\nendian: big\n"
      "space: left-posterior-superior\nspace directions: (1,0,0) (0,1,0) (0,0,2)\n\n");
  const Bytes packed = gzipped(samples(v, true));
  gz.insert(gz.end(), packed.begin(), packed.end());
  StatusOr<VolumeData> g = load_nrrd(write_file("gz.nrrd", gz));
  ASSERT_TRUE(g.ok()) << g.status().message();
  for (int i = 0; i < 24; ++i) EXPECT_NEAR(g->grid.values[i], i / 23.0, 1e-6);
  EXPECT_EQ(g->grid.spacing, Vec3(1, 1, 2));
  // i runs to the left (world +x), j to the back (world -z), k up (world +y).
  EXPECT_EQ(g->orientation.axis[0], 0);
  EXPECT_FALSE(g->orientation.flip[0]);
  EXPECT_EQ(g->orientation.axis[1], 2);
  EXPECT_FALSE(g->orientation.flip[1]);
  EXPECT_EQ(g->orientation.axis[2], 1);
  EXPECT_TRUE(g->orientation.flip[2]);

  // Detached header.
  write_file("detached.raw", data);
  StatusOr<VolumeData> d = load_nrrd(write_file(
      "detached.nhdr", text_bytes("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\n"
                                  "encoding: raw\ndata file: ibrac_volume_detached.raw\n")));
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->grid.values, r->grid.values);
}

TEST(VolumeIo, RejectsBrokenNrrd) {
  const std::string head = "NRRD0004\ntype: uint8\ndimension: 3\nencoding: raw\n";
  Bytes t = text_bytes(head + "sizes: 4 3 2\n\n");
  t.resize(t.size() + 20, 1);
  expect_error(load_nrrd(write_file("trunc.nrrd", t)), StatusCode::kCorrupt, "trunc.nrrd",
               "header claims 4x3x2 uint8 = 24 bytes but the data holds 20 bytes");
  expect_error(load_nrrd(write_file("zero.nrrd", text_bytes(head + "sizes: 4 0 2\n\n"))),
               StatusCode::kCorrupt, "zero.nrrd", "4x0x2");
  expect_error(load_nrrd(write_file("huge.nrrd", text_bytes(head + "sizes: 60000 60000 500\n\n"))),
               StatusCode::kLimit, "huge.nrrd", "more than the limit");
  expect_error(
      load_nrrd(write_file("bomb.nrrd", text_bytes("NRRD0004\ntype: float\ndimension: 3\n"
                                                   "encoding: gzip\nsizes: 1000 1000 500\n\n"
                                                   "0123456789"))),
      StatusCode::kCorrupt, "bomb.nrrd", "cannot expand that far");
  expect_error(load_nrrd(write_file("dim.nrrd", text_bytes("NRRD0004\ntype: uint8\ndimension: 2\n"
                                                           "sizes: 4 3\nencoding: raw\n\n"))),
               StatusCode::kUnsupported, "dim.nrrd", "dimension is 2");
  expect_error(load_nrrd(write_file("magic.nrrd", text_bytes("PNRRD\n\n"))), StatusCode::kCorrupt,
               "magic.nrrd", "not a NRRD file");
  expect_error(load_nrrd(write_file("nodata.nhdr", text_bytes(head + "sizes: 4 3 2\n"
                                                                     "data file: nowhere.raw\n"))),
               StatusCode::kNotFound, "nowhere.raw", "no such file");
  Bytes junk = text_bytes("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n\n");
  junk.resize(junk.size() + 30, 0xab);
  expect_error(load_nrrd(write_file("junk.nrrd", junk)), StatusCode::kCorrupt, "junk.nrrd",
               "the data is not gzip");
  // Gzip magic, then garbage: teem's own error, on one line.
  Bytes bad_gz =
      text_bytes("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n\n");
  const Bytes head_gz = {0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 0xff, 0xff, 0xff, 0xff};
  bad_gz.insert(bad_gz.end(), head_gz.begin(), head_gz.end());
  expect_error(load_nrrd(write_file("badgz.nrrd", bad_gz)), StatusCode::kCorrupt, "badgz.nrrd",
               "teem could not read it");
}

// --- dispatch ---

TEST(VolumeIo, DispatchesOnExtensionAndRawOptions) {
  RawVolumeOptions none;
  EXPECT_TRUE(is_volume_file("a/brain.DEN", none));
  EXPECT_TRUE(is_volume_file("x.nii.gz", none));
  EXPECT_TRUE(is_volume_file("x.Nii", none));
  EXPECT_TRUE(is_volume_file("x.nhdr", none));
  EXPECT_TRUE(is_volume_file("x.nrrd", none));
  EXPECT_TRUE(is_volume_file("x.raw.gz", none));
  EXPECT_FALSE(is_volume_file("bunny.obj", none));
  EXPECT_FALSE(is_volume_file("x.gz", none));
  EXPECT_TRUE(is_volume_file("bunny.obj", raw_options(1, 1, 1, RawType::kUint8, false)));

  const std::string odd = write_file("voxels.bin", Bytes(24, 9));
  expect_error(load_volume_file(odd, none), StatusCode::kUnsupported, "voxels.bin",
               "unknown volume format");
  StatusOr<VolumeData> raw = load_volume_file(odd, raw_options(4, 3, 2, RawType::kUint8, false));
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  EXPECT_EQ(raw->format, "raw");
  expect_error(load_volume_file(temp_path("gone.nii"), none), StatusCode::kNotFound, "gone.nii",
               "no such file");

  const VolumeSettings settings;
  StatusOr<std::shared_ptr<const ModelRenderer>> scene =
      load_volume_scene(write_file("scene.den", den_file(4, 3, 2, 24, 24)), none, settings);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  // World x shows volume z (2 voxels), y volume y (3), z volume x (4): largest side 2.
  EXPECT_EQ((*scene)->bounds().hi, Vec3(0.5, 0.75, 1.0));
  const Status missing = load_volume_scene(temp_path("none.den"), none, settings).status();
  EXPECT_EQ(missing.code(), StatusCode::kNotFound);
}

TEST(VolumeIo, OrientationFromRasIsARotation) {
  const int lps[3] = {-1, -2, 3};
  const VolumeOrientation o = orientation_from_ras(lps);
  EXPECT_EQ(o.axis[0], 0);
  EXPECT_FALSE(o.flip[0]);
  const int degenerate[3] = {1, 1, 3};
  const VolumeOrientation d = orientation_from_ras(degenerate);
  EXPECT_EQ(d.axis[0], 0);
  EXPECT_EQ(d.axis[1], 1);
  EXPECT_EQ(d.axis[2], 2);
}

}  // namespace
}  // namespace ibrac
