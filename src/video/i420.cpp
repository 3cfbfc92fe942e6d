#include "video/i420.h"

#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define IBRAC_I420_AVX2 1
#endif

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

namespace {

// The whole 2x2 blocks cx0 .. cx1 - 1 of the row pair r0, r1: each block's four pixels read once
// for its luma and its chroma, with no bounds tests.
void blocks_scalar(const Rgb8* r0, const Rgb8* r1, uint8_t* y0, uint8_t* y1, uint8_t* u, uint8_t* v,
                   int cx0, int cx1) {
  for (int cx = cx0; cx < cx1; ++cx) {
    const Rgb8 a = r0[2 * cx], b = r0[2 * cx + 1], c = r1[2 * cx], d = r1[2 * cx + 1];
    y0[2 * cx] = luma(a);
    y0[2 * cx + 1] = luma(b);
    y1[2 * cx] = luma(c);
    y1[2 * cx + 1] = luma(d);
    put_chroma(a.r + b.r + c.r + d.r, a.g + b.g + c.g + d.g, a.b + b.b + c.b + d.b, 4, &u[cx],
               &v[cx]);
  }
}

#ifdef IBRAC_I420_AVX2
static_assert(sizeof(Rgb8) == 3, "the AVX2 kernel reads pixels as packed RGB bytes");

// Byte `o`, o + 3, o + 6, o + 9 of each lane (one channel of 4 pixels) as 32-bit lanes.
[[gnu::target("avx2")]] inline __m256i pick_channel(__m256i split, int o) {
  const __m128i m =
      _mm_setr_epi8(static_cast<char>(o), -1, -1, -1, static_cast<char>(o + 3), -1, -1, -1,
                    static_cast<char>(o + 6), -1, -1, -1, static_cast<char>(o + 9), -1, -1, -1);
  return _mm256_shuffle_epi8(split, _mm256_broadcastsi128_si256(m));
}

// The R, G and B of the 8 pixels at p (24 bytes; 32 are read) as 32-bit lanes, in order.
[[gnu::target("avx2")]] inline void load_8_pixels(const Rgb8* p, __m256i* r, __m256i* g,
                                                  __m256i* b) {
  const __m256i raw = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  // Bytes 0-15 to the low lane, 12-27 to the high one: pixels 0-3 and 4-7 each start a lane.
  const __m256i split = _mm256_permutevar8x32_epi32(raw, _mm256_setr_epi32(0, 1, 2, 3, 3, 4, 5, 6));
  *r = pick_channel(split, 0);
  *g = pick_channel(split, 1);
  *b = pick_channel(split, 2);
}

// luma() of 8 pixels, as 32-bit lanes.
[[gnu::target("avx2")]] inline __m256i luma_8(__m256i r, __m256i g, __m256i b) {
  __m256i s = _mm256_mullo_epi32(r, _mm256_set1_epi32(kYr));
  s = _mm256_add_epi32(s, _mm256_mullo_epi32(g, _mm256_set1_epi32(kYg)));
  s = _mm256_add_epi32(s, _mm256_mullo_epi32(b, _mm256_set1_epi32(kYb)));
  s = _mm256_srai_epi32(_mm256_add_epi32(s, _mm256_set1_epi32(32768)), 16);
  return _mm256_add_epi32(s, _mm256_set1_epi32(16));
}

// 8 lanes of 0..255 (luma cannot leave it) to 8 bytes at out.
[[gnu::target("avx2")]] inline void store_8_bytes(__m256i v, uint8_t* out) {
  const __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(w, w));
}

// put_chroma(n = 4) of lanes 0, 1, 4, 5 of the sums (what hadd leaves there), into 4 bytes.
[[gnu::target("avx2")]] inline void store_chroma_4(__m256i sr, __m256i sg, __m256i sb, int cr,
                                                   int cg, int cb, uint8_t* out) {
  __m256i s = _mm256_mullo_epi32(sr, _mm256_set1_epi32(cr));
  s = _mm256_add_epi32(s, _mm256_mullo_epi32(sg, _mm256_set1_epi32(cg)));
  s = _mm256_add_epi32(s, _mm256_mullo_epi32(sb, _mm256_set1_epi32(cb)));
  s = _mm256_srai_epi32(_mm256_add_epi32(s, _mm256_set1_epi32(1 << 17)), 18);
  s = _mm256_add_epi32(s, _mm256_set1_epi32(128));
  // Lanes 0, 1 and 4, 5 to 0..3, clamped to 0..255 by the saturating packs.
  s = _mm256_permutevar8x32_epi32(s, _mm256_setr_epi32(0, 1, 4, 5, 0, 1, 4, 5));
  const __m128i w = _mm_packs_epi32(_mm256_castsi256_si128(s), _mm256_castsi256_si128(s));
  const uint32_t four = static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_packus_epi16(w, w)));
  std::memcpy(out, &four, 4);
}

// blocks_scalar of 4 blocks at a time (8 pixels of each row) while 32 bytes can be read from
// the second row; returns the first block it left to blocks_scalar.
[[gnu::target("avx2")]] int blocks_avx2(const Rgb8* r0, const Rgb8* r1, uint8_t* y0, uint8_t* y1,
                                        uint8_t* u, uint8_t* v, int w) {
  int cx = 0;
  // Pixels 2cx .. 2cx + 7 and the 8 bytes after them (32 bytes from pixel 2cx) in the row.
  for (; 2 * cx + 11 <= w; cx += 4) {
    __m256i ra, ga, ba, rb, gb, bb;
    load_8_pixels(r0 + 2 * cx, &ra, &ga, &ba);
    load_8_pixels(r1 + 2 * cx, &rb, &gb, &bb);
    store_8_bytes(luma_8(ra, ga, ba), y0 + 2 * cx);
    store_8_bytes(luma_8(rb, gb, bb), y1 + 2 * cx);
    // Column sums, then pairs: hadd leaves blocks 0, 1 in lanes 0, 1 and 2, 3 in lanes 4, 5.
    __m256i sr = _mm256_add_epi32(ra, rb), sg = _mm256_add_epi32(ga, gb);
    __m256i sb = _mm256_add_epi32(ba, bb);
    sr = _mm256_hadd_epi32(sr, sr);
    sg = _mm256_hadd_epi32(sg, sg);
    sb = _mm256_hadd_epi32(sb, sb);
    store_chroma_4(sr, sg, sb, kCbR, kCbG, kCbB, u + cx);
    store_chroma_4(sr, sg, sb, kCrR, kCrG, kCrB, v + cx);
  }
  return cx;
}

#endif  // IBRAC_I420_AVX2

// Two rows at a time, the whole blocks by `kernel` (which returns the first block it left)
// then blocks_scalar; the blocks of an odd edge as the plain twin does them.
template <class Kernel>
void rgb_to_i420_with(const ColorImage& rgb, I420Image* out, Kernel kernel) {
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
    const int done = kernel(r0, r1, y0, y1, u, v, w);
    blocks_scalar(r0, r1, y0, y1, u, v, done, w / 2);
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

int no_kernel(const Rgb8*, const Rgb8*, uint8_t*, uint8_t*, uint8_t*, uint8_t*, int) {
  return 0;
}

}  // namespace

void rgb_to_i420_scalar(const ColorImage& rgb, I420Image* out) {
  rgb_to_i420_with(rgb, out, no_kernel);
}

bool rgb_to_i420_avx2(const ColorImage& rgb, I420Image* out) {
#ifdef IBRAC_I420_AVX2
  if (!__builtin_cpu_supports("avx2")) return false;
  rgb_to_i420_with(rgb, out, blocks_avx2);
  return true;
#else
  (void)rgb;
  (void)out;
  return false;  // not an x86-64 build: the scalar kernel
#endif
}

void rgb_to_i420(const ColorImage& rgb, I420Image* out) {
  if (!rgb_to_i420_avx2(rgb, out)) rgb_to_i420_scalar(rgb, out);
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
