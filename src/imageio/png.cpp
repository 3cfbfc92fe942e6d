#include "imageio/png.h"

#include <png.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace ibrac {
namespace {

// deflate cannot compress better than about 1032:1, and the densest PNG stores one bit per
// pixel; an image that would need more than this many pixels per file byte is a lie.
constexpr uint64_t kMaxPixelsPerFileByte = 8 * 1100;

struct ImageGuard {
  png_image* image;
  ~ImageGuard() { png_image_free(image); }
};

}  // namespace

Status write_png(const std::string& path, const ColorImage& img) {
  static_assert(sizeof(Rgb8) == 3);
  if (img.width <= 0 || img.height <= 0 || img.size() != size_t(img.width) * size_t(img.height))
    return invalid_argument(path + ": cannot write an empty image");
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(img.width);
  image.height = static_cast<png_uint_32>(img.height);
  image.format = PNG_FORMAT_RGB;
  const int ok =
      png_image_write_to_file(&image, path.c_str(), 0, img.pixels.data(), img.width * 3, nullptr);
  std::string message = image.message;
  png_image_free(&image);
  if (!ok) return io_error(path + ": cannot write PNG: " + message);
  return Status::Ok();
}

StatusOr<ColorImage> read_png(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return not_found(path + ": no such file");
  const uintmax_t file_size = std::filesystem::file_size(path, ec);
  if (ec) return io_error(path + ": " + ec.message());

  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  ImageGuard guard{&image};
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    return corrupt(path + ": not a readable PNG: " + image.message);
  if (image.width == 0 || image.height == 0 || image.width > kMaxPngSide ||
      image.height > kMaxPngSide)
    return limit_exceeded(path + ": PNG size " + std::to_string(image.width) + "x" +
                          std::to_string(image.height) + " is outside 1.." +
                          std::to_string(kMaxPngSide));
  if (uint64_t(image.width) * image.height > kMaxPixelsPerFileByte * file_size)
    return corrupt(path + ": PNG header claims " + std::to_string(image.width) + "x" +
                   std::to_string(image.height) + " pixels, more than a " +
                   std::to_string(file_size) + "-byte file can hold");

  // Gray, palette, 16-bit and alpha inputs are all converted to 8-bit RGB by libpng; alpha
  // is composited on black, the background of ibrac's own frames.
  image.format = PNG_FORMAT_RGB;
  ColorImage out(static_cast<int>(image.width), static_cast<int>(image.height));
  png_color black{0, 0, 0};
  if (!png_image_finish_read(&image, &black, out.pixels.data(), out.width * 3, nullptr))
    return corrupt(path + ": damaged PNG: " + image.message);
  return out;
}

}  // namespace ibrac
