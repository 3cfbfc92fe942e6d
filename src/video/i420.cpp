#include "video/i420.h"

#include "base/hash.h"

namespace ibrac::video {
namespace {

// docs/video-stream.md section 6: BT.709 coefficients x 2^16 (each chroma row sums to 0, so
// grey stays at 128).
constexpr int kYr = 11966, kYg = 40254, kYb = 4064;
constexpr int kCbR = -6596, kCbG = -22188, kCbB = 28784;
constexpr int kCrR = 28784, kCrG = -26145, kCrB = -2639;
constexpr int kInvY = 76309, kInvRCr = 117489, kInvGCb = 13975, kInvGCr = 34925, kInvBCb = 138438;

uint8_t clamp_u8(int v) {
  return static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
}

}  // namespace

void rgb_to_i420(const ColorImage& rgb, I420Image* out) {
  const int w = rgb.width, h = rgb.height;
  out->width = w;
  out->height = h;
  const int cw = out->chroma_width(), ch = out->chroma_height();
  out->y.resize(static_cast<size_t>(w) * h);
  out->u.resize(static_cast<size_t>(cw) * ch);
  out->v.resize(static_cast<size_t>(cw) * ch);
  for (size_t i = 0; i < rgb.pixels.size(); ++i) {
    const Rgb8 p = rgb.pixels[i];
    out->y[i] = static_cast<uint8_t>(16 + ((kYr * p.r + kYg * p.g + kYb * p.b + 32768) >> 16));
  }
  for (int cy = 0; cy < ch; ++cy) {
    for (int cx = 0; cx < cw; ++cx) {
      int sr = 0, sg = 0, sb = 0, n = 0;
      for (int y = 2 * cy; y < 2 * cy + 2 && y < h; ++y)
        for (int x = 2 * cx; x < 2 * cx + 2 && x < w; ++x) {
          const Rgb8 p = rgb.at(x, y);
          sr += p.r;
          sg += p.g;
          sb += p.b;
          ++n;
        }
      const int s = 16 + (n == 4 ? 2 : (n == 2 ? 1 : 0));
      const int half = 1 << (s - 1);
      const size_t c = static_cast<size_t>(cy) * cw + cx;
      out->u[c] = clamp_u8(128 + ((kCbR * sr + kCbG * sg + kCbB * sb + half) >> s));
      out->v[c] = clamp_u8(128 + ((kCrR * sr + kCrG * sg + kCrB * sb + half) >> s));
    }
  }
}

void i420_to_rgb(const I420Image& yuv, ColorImage* out) {
  const int w = yuv.width, h = yuv.height, cw = yuv.chroma_width();
  *out = ColorImage(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t c = static_cast<size_t>(y / 2) * cw + x / 2;
      const int yc = kInvY * (yuv.y[static_cast<size_t>(y) * w + x] - 16) + 32768;
      const int d = yuv.u[c] - 128, e = yuv.v[c] - 128;
      out->at(x, y) =
          Rgb8{clamp_u8((yc + kInvRCr * e) >> 16), clamp_u8((yc - kInvGCb * d - kInvGCr * e) >> 16),
               clamp_u8((yc + kInvBCb * d) >> 16)};
    }
  }
}

uint64_t i420_hash(const I420Image& image) {
  uint64_t h = fnv1a64(image.y.data(), image.y.size());
  h = fnv1a64(image.u.data(), image.u.size(), h);
  return fnv1a64(image.v.data(), image.v.size(), h);
}

}  // namespace ibrac::video
