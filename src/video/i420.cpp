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

void size_planes(int w, int h, I420Image* out) {
  out->width = w;
  out->height = h;
  out->y.resize(static_cast<size_t>(w) * h);
  out->u.resize(static_cast<size_t>(out->chroma_width()) * out->chroma_height());
  out->v.resize(out->u.size());
}

uint8_t luma(Rgb8 p) {
  return static_cast<uint8_t>(16 + ((kYr * p.r + kYg * p.g + kYb * p.b + 32768) >> 16));
}

// The chroma of the block (2cx, 2cy) from its channel sums over n pixels (4, or 2 or 1 at an
// odd width's or height's edge): the mean, rounded, as one shift.
void put_chroma(int sr, int sg, int sb, int n, uint8_t* u, uint8_t* v) {
  const int s = 16 + (n == 4 ? 2 : (n == 2 ? 1 : 0));
  const int half = 1 << (s - 1);
  *u = clamp_u8(128 + ((kCbR * sr + kCbG * sg + kCbB * sb + half) >> s));
  *v = clamp_u8(128 + ((kCrR * sr + kCrG * sg + kCrB * sb + half) >> s));
}

void chroma_block(const ColorImage& rgb, int cx, int cy, I420Image* out) {
  int sr = 0, sg = 0, sb = 0, n = 0;
  for (int y = 2 * cy; y < 2 * cy + 2 && y < rgb.height; ++y)
    for (int x = 2 * cx; x < 2 * cx + 2 && x < rgb.width; ++x) {
      const Rgb8 p = rgb.at(x, y);
      sr += p.r;
      sg += p.g;
      sb += p.b;
      ++n;
    }
  const size_t c = static_cast<size_t>(cy) * out->chroma_width() + cx;
  put_chroma(sr, sg, sb, n, &out->u[c], &out->v[c]);
}

}  // namespace

void rgb_to_i420_plain(const ColorImage& rgb, I420Image* out) {
  size_planes(rgb.width, rgb.height, out);
  for (size_t i = 0; i < rgb.pixels.size(); ++i) out->y[i] = luma(rgb.pixels[i]);
  for (int cy = 0; cy < out->chroma_height(); ++cy)
    for (int cx = 0; cx < out->chroma_width(); ++cx) chroma_block(rgb, cx, cy, out);
}

// Two rows at a time: each whole 2x2 block's four pixels read once for its luma and its chroma,
// with no bounds tests; the blocks of an odd edge as the plain twin does them.
void rgb_to_i420(const ColorImage& rgb, I420Image* out) {
  const int w = rgb.width, h = rgb.height;
  size_planes(w, h, out);
  const int cw = out->chroma_width();
  for (int cy = 0; cy < h / 2; ++cy) {
    const Rgb8* r0 = rgb.pixels.data() + static_cast<size_t>(2 * cy) * w;
    const Rgb8* r1 = r0 + w;
    uint8_t* y0 = out->y.data() + static_cast<size_t>(2 * cy) * w;
    uint8_t* y1 = y0 + w;
    uint8_t* u = out->u.data() + static_cast<size_t>(cy) * cw;
    uint8_t* v = out->v.data() + static_cast<size_t>(cy) * cw;
    for (int cx = 0; cx < w / 2; ++cx) {
      const Rgb8 a = r0[2 * cx], b = r0[2 * cx + 1], c = r1[2 * cx], d = r1[2 * cx + 1];
      y0[2 * cx] = luma(a);
      y0[2 * cx + 1] = luma(b);
      y1[2 * cx] = luma(c);
      y1[2 * cx + 1] = luma(d);
      put_chroma(a.r + b.r + c.r + d.r, a.g + b.g + c.g + d.g, a.b + b.b + c.b + d.b, 4, &u[cx],
                 &v[cx]);
    }
    if (w % 2) {
      y0[w - 1] = luma(r0[w - 1]);
      y1[w - 1] = luma(r1[w - 1]);
      chroma_block(rgb, w / 2, cy, out);
    }
  }
  if (h % 2) {
    const size_t last = static_cast<size_t>(h - 1) * w;
    for (int x = 0; x < w; ++x) out->y[last + x] = luma(rgb.pixels[last + x]);
    for (int cx = 0; cx < cw; ++cx) chroma_block(rgb, cx, h / 2, out);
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
