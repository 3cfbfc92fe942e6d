#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "imageio/png.h"
#include "imageio/psnr.h"

namespace ibrac {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("ibrac_imageio_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

ColorImage pattern(int w, int h) {
  ColorImage img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at(x, y) = Rgb8{uint8_t(x * 7 + y), uint8_t(255 - x * 3), uint8_t((x ^ y) * 11)};
  return img;
}

TEST(Png, RoundTripIsExact) {
  const ColorImage img = pattern(37, 21);
  const std::string path = temp_path("roundtrip.png");
  ASSERT_TRUE(write_png(path, img).ok());
  StatusOr<ColorImage> back = read_png(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->height, 21);
  EXPECT_TRUE(back->pixels == img.pixels);
  std::filesystem::remove(path);
}

TEST(Png, GarbageFailsNamingTheFile) {
  const std::string path = temp_path("garbage.png");
  {
    std::ofstream f(path, std::ios::binary);
    f << "this is not a png file at all, just some text";
  }
  StatusOr<ColorImage> r = read_png(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().message();
  EXPECT_EQ(r.status().code(), StatusCode::kCorrupt);
  std::filesystem::remove(path);
}

TEST(Png, TruncatedFileFails) {
  const std::string path = temp_path("truncated.png");
  ASSERT_TRUE(write_png(path, pattern(64, 64)).ok());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  StatusOr<ColorImage> r = read_png(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(path), std::string::npos);
  std::filesystem::remove(path);
}

TEST(Png, MissingFileIsNotFound) {
  StatusOr<ColorImage> r = read_png("/nonexistent/dir/x.png");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(r.status().message(), "/nonexistent/dir/x.png: no such file");
}

TEST(Png, UnwritablePathFails) {
  Status s = write_png("/nonexistent/dir/x.png", pattern(4, 4));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent/dir/x.png"), std::string::npos);
}

TEST(Psnr, IdenticalIsInfinite) {
  const ColorImage a = pattern(8, 8);
  EXPECT_TRUE(std::isinf(psnr_rgb(a, a)));
}

TEST(Psnr, KnownValue) {
  // One channel of one pixel in four differs by 16: MSE = 256 / 12.
  ColorImage a(2, 2, Rgb8{100, 100, 100}), b = a;
  b.at(1, 0).g = 116;
  EXPECT_DOUBLE_EQ(mse_rgb(a, b), 256.0 / 12.0);
  EXPECT_NEAR(psnr_rgb(a, b), 10.0 * std::log10(255.0 * 255.0 * 12.0 / 256.0), 1e-12);
  EXPECT_NEAR(psnr_rgb(a, b), 34.8402, 1e-4);
}

TEST(Psnr, UniformErrorOfOne) {
  ColorImage a(3, 5, Rgb8{10, 20, 30}), b(3, 5, Rgb8{11, 19, 31});
  EXPECT_NEAR(psnr_rgb(a, b), 20.0 * std::log10(255.0), 1e-12);  // 48.1308 dB
}

}  // namespace
}  // namespace ibrac
