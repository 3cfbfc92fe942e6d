// Image<T>: a plain row-major pixel array, and the pixel types of ibrac.
// Standard library only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace ibrac {

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb8& o) const { return !(*this == o); }
};

// View depth of a pixel that shows no surface.
inline constexpr float kBackgroundDepth = std::numeric_limits<float>::infinity();

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> pixels;

  Image() = default;
  Image(int w, int h, T fill = T{})
      : width(w), height(h), pixels(static_cast<size_t>(w) * static_cast<size_t>(h), fill) {}
  size_t size() const { return pixels.size(); }
  T& at(int x, int y) { return pixels[static_cast<size_t>(y) * width + x]; }
  const T& at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x]; }
  T& operator[](size_t i) { return pixels[i]; }
  const T& operator[](size_t i) const { return pixels[i]; }
};

using ColorImage = Image<Rgb8>;
using DepthImage = Image<float>;

}  // namespace ibrac
