// The capped reader on good, damaged, oversized and missing files (file_reader.h).
#include "fileio/file_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace ibrac {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<uint8_t>;

class FileReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("ibrac_fileio_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const Bytes& bytes) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
    return path;
  }
  std::string write_gz(const std::string& name, const Bytes& bytes) {
    return write(name, gzip_bytes(bytes.data(), bytes.size()));
  }

  fs::path dir_;
};

Bytes counting(size_t n) {
  Bytes b(n);
  for (size_t i = 0; i < n; ++i) b[i] = static_cast<uint8_t>(i * 7 + i / 251);
  return b;
}

Bytes concat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

void expect_error(const Status& s, StatusCode code, const std::string& path,
                  const std::string& what) {
  EXPECT_EQ(s.code(), code) << s.message();
  EXPECT_EQ(s.message().rfind(path + ": ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
}

TEST_F(FileReaderTest, PlainReads) {
  const Bytes data = counting(5000);
  const std::string path = write("plain.bin", data);
  EXPECT_EQ(regular_file_size(path).value(), 5000u);
  EXPECT_EQ(read_file(path, 5000).value(), data);
  EXPECT_EQ(read_file_range(path, 100, 3).value(), Bytes(data.begin() + 100, data.begin() + 103));
  EXPECT_TRUE(read_file_range(path, 5000, 0).value().empty());
  expect_error(read_file(path, 4999).status(), StatusCode::kLimit, path,
               "holds 5000 bytes, more than the limit of 4999 bytes");
  expect_error(read_file_range(path, 4990, 20).status(), StatusCode::kIo, path,
               "read 10 of 20 bytes");
  expect_error(read_file_range(path, 0, kMaxFileReadBytes + 1).status(), StatusCode::kLimit, path,
               "more than the limit of 16 GiB");
}

TEST_F(FileReaderTest, MissingFilesAndFolders) {
  const std::string missing = (dir_ / "missing.gz").string();
  for (const Status& s : {regular_file_size(missing).status(), read_file(missing, 10).status(),
                          read_gzip_file(missing, 10).status()}) {
    EXPECT_EQ(s.code(), StatusCode::kNotFound);
    EXPECT_EQ(s.message(), missing + ": no such file");
  }
  const std::string folder = dir_.string();
  expect_error(read_file(folder, 10).status(), StatusCode::kIo, folder, "not a regular file");
  expect_error(read_gzip_prefix(folder, 10).status(), StatusCode::kIo, folder,
               "not a regular file");
}

TEST_F(FileReaderTest, GzipRoundTripsAndJoinsMembers) {
  const Bytes a = counting(300000), b = counting(1234);
  const std::string one = write_gz("one.gz", a);
  EXPECT_EQ(read_gzip_file(one, a.size()).value(), a);
  // Two members are one stream; bytes after the last member that are not gzip are ignored.
  const Bytes two_members = concat(gzip_bytes(a.data(), a.size()), gzip_bytes(b.data(), b.size()));
  const std::string two = write("two.gz", concat(two_members, Bytes{'j', 'u', 'n', 'k'}));
  EXPECT_EQ(read_gzip_file(two, a.size() + b.size()).value(), concat(a, b));
  const std::string empty = write_gz("empty.gz", {});
  EXPECT_TRUE(read_gzip_file(empty, 0).value().empty());
}

TEST_F(FileReaderTest, GzipInflationIsBounded) {
  const Bytes zeros(1 << 20, 0);
  const std::string path = write_gz("zeros.gz", zeros);
  auto small = read_gzip_file(path, 1000);
  ASSERT_FALSE(small.ok());
  expect_error(small.status(), StatusCode::kLimit, path, "inflates to more than 1000 bytes");
  auto exact = read_gzip_file(path, zeros.size());
  ASSERT_TRUE(exact.ok()) << exact.status().message();
  EXPECT_EQ(exact->size(), zeros.size());
  expect_error(read_gzip_file(path, zeros.size() - 1).status(), StatusCode::kLimit, path,
               "inflates to more than");
  // A cap beyond kMaxFileReadBytes is kMaxFileReadBytes.
  EXPECT_EQ(read_gzip_file(path, ~uint64_t{0}).value().size(), zeros.size());
}

TEST_F(FileReaderTest, GzipPrefixStopsOnePastTheCap) {
  const Bytes data = counting(100000);
  const std::string path = write_gz("prefix.gz", data);
  EXPECT_EQ(read_gzip_prefix(path, 348).value(), Bytes(data.begin(), data.begin() + 349));
  EXPECT_EQ(read_gzip_prefix(path, data.size()).value(), data);
  EXPECT_EQ(read_gzip_prefix(path, data.size() - 1).value(), data);
  EXPECT_EQ(read_gzip_prefix(path, 10 * data.size()).value(), data);
  EXPECT_EQ(read_gzip_prefix(path, 0).value().size(), 1u);
}

TEST_F(FileReaderTest, DamagedGzip) {
  const Bytes data = counting(200000);
  const Bytes packed = gzip_bytes(data.data(), data.size());

  const std::string plain = write("plain.gz", data);
  expect_error(read_gzip_file(plain, data.size()).status(), StatusCode::kCorrupt, plain,
               "not a gzip file (no gzip magic)");
  const std::string tiny = write("tiny.gz", {0x1f});
  expect_error(read_gzip_file(tiny, 10).status(), StatusCode::kCorrupt, tiny, "no gzip magic");

  const std::string cut =
      write("cut.gz", Bytes(packed.begin(), packed.begin() + packed.size() / 2));
  expect_error(read_gzip_file(cut, data.size()).status(), StatusCode::kCorrupt, cut,
               "gzip stream is truncated after");
  // A prefix that ends before the damage is fine: nothing past it is read.
  EXPECT_EQ(read_gzip_prefix(cut, 100).value().size(), 101u);

  const std::string no_trailer = write("trailer.gz", Bytes(packed.begin(), packed.end() - 4));
  expect_error(read_gzip_file(no_trailer, data.size()).status(), StatusCode::kCorrupt, no_trailer,
               "truncated");

  Bytes flipped = packed;
  flipped[flipped.size() / 2] ^= 0x5a;
  flipped[flipped.size() / 2 + 1] ^= 0xa5;
  const std::string bad = write("flipped.gz", flipped);
  expect_error(read_gzip_file(bad, data.size()).status(), StatusCode::kCorrupt, bad, "gzip stream");

  const std::string garbage =
      write("garbage.gz", {0x1f, 0x8b, 0x08, 0x00, 't', 'h', 'i', 's', ' ', 'i', 's', ' ', 'n'});
  expect_error(read_gzip_file(garbage, 100).status(), StatusCode::kCorrupt, garbage, "gzip stream");
}

TEST(ByteCountText, NamesWholeUnits) {
  EXPECT_EQ(byte_count_text(1000), "1000 bytes");
  EXPECT_EQ(byte_count_text(1 << 20), "1 MiB");
  EXPECT_EQ(byte_count_text(uint64_t{16} << 20), "16 MiB");
  EXPECT_EQ(byte_count_text(uint64_t{2} << 30), "2 GiB");
  EXPECT_EQ(byte_count_text((uint64_t{1} << 20) + 1), "1048577 bytes");
}

}  // namespace
}  // namespace ibrac
