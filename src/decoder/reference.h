// Reference: an image that new frames are predicted from, as both sides hold it: the camera,
// the RGB8 color and the quantized depth codes (depth_mapping.h), plus the inverse depths the
// epipolar walk reads, derived from the codes.
#pragma once

#include <cstdint>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "decoder/depth_mapping.h"
#include "decoder/parallel_rows.h"

namespace ibrac {

struct Reference {
  uint32_t frame_number = 0;
  Camera camera;
  ColorImage color;
  std::vector<uint16_t> depth_code;  // row-major, 0 = background
  std::vector<double> inv_depth;     // code_to_inv_depth of each code
  // Pixels with no depth (code 0) whose color is not the background: a volume's translucent
  // parts, where opacity never reached the depth level. The reference saw something there but
  // cannot place it in depth, so a ray over such a pixel is never a definite miss (6.4).
  std::vector<uint8_t> translucent;
  // Version 2 (section 5.6): 1 where the pixel's color depends on the view direction, so that
  // R_I renders what would take its color from there (6.8); empty when nothing is marked.
  std::vector<uint8_t> view_dependent;
  // max_inv[L] holds, for each block of 2^(L+1) x 2^(L+1) pixels, the largest inverse depth
  // (the nearest surface) in it, +inf where the block has a translucent pixel: the hierarchical
  // walk skips blocks the ray is in front of and that hold nothing it must notice.
  std::vector<std::vector<double>> max_inv;
  std::vector<int> max_inv_width;  // blocks per row at each level
};

inline constexpr int kMaxInvLevels = 5;            // blocks of 2 .. 32 pixels
inline constexpr double kTranslucentMark = 1e300;  // above every inverse depth

// Builds max_inv from inv_depth: the plain definition, one source pixel at a time (the oracle
// of build_max_pyramid, tests/reference_test).
inline void build_max_pyramid_plain(Reference* ref) {
  ref->max_inv.clear();
  ref->max_inv.reserve(kMaxInvLevels);
  ref->max_inv_width.clear();
  const std::vector<double>* src = &ref->inv_depth;
  int w = ref->color.width, h = ref->color.height;
  for (int level = 0; level < kMaxInvLevels; ++level) {
    const int nw = (w + 1) / 2, nh = (h + 1) / 2;
    std::vector<double> dst(static_cast<size_t>(nw) * nh, 0.0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double& m = dst[static_cast<size_t>(y / 2) * nw + x / 2];
        const size_t i = static_cast<size_t>(y) * w + x;
        const double v = level == 0 && ref->translucent[i] ? kTranslucentMark : (*src)[i];
        if (v > m) m = v;
      }
    ref->max_inv.push_back(std::move(dst));
    ref->max_inv_width.push_back(nw);
    src = &ref->max_inv.back();
    w = nw;
    h = nh;
  }
}

// Block rows [by0, by1) of one level of build_max_pyramid into dst (the level's nw x nh
// values): `at(i)` is the source value at index i of a w x h level. Each block folds its (up to)
// four values in the order the plain loop visits them (its row above, left to right, then its
// row below) with the plain loop's `v > m`, so the result is the plain one's bit for bit, even
// for NaNs. Block row `by` reads source rows 2 by and 2 by + 1 only.
template <class At>
void max_of_block_rows(int w, int h, At at, int by0, int by1, double* dst) {
  const int nw = (w + 1) / 2, full = w / 2;
  const auto fold = [](double m, double v) { return v > m ? v : m; };
  for (int by = by0; by < by1; ++by) {
    const size_t r0 = static_cast<size_t>(2 * by) * w, r1 = r0 + w;
    double* d = dst + static_cast<size_t>(by) * nw;
    if (2 * by + 1 < h) {
      for (int bx = 0; bx < full; ++bx) {
        const size_t x = 2 * static_cast<size_t>(bx);
        d[bx] = fold(fold(fold(fold(0.0, at(r0 + x)), at(r0 + x + 1)), at(r1 + x)), at(r1 + x + 1));
      }
      if (full < nw) d[full] = fold(fold(0.0, at(r0 + w - 1)), at(r1 + w - 1));
    } else {
      for (int bx = 0; bx < full; ++bx) {
        const size_t x = 2 * static_cast<size_t>(bx);
        d[bx] = fold(fold(0.0, at(r0 + x)), at(r0 + x + 1));
      }
      if (full < nw) d[full] = fold(0.0, at(r0 + w - 1));
    }
  }
}

// One whole level into *dst (resized; its storage is reused).
template <class At>
void max_of_blocks(int w, int h, At at, std::vector<double>* dst) {
  const int nw = (w + 1) / 2, nh = (h + 1) / 2;
  dst->resize(static_cast<size_t>(nw) * nh);
  max_of_block_rows(w, h, at, 0, nh, dst->data());
}

// build_max_pyramid_plain's result, a block at a time, in the levels' existing storage.
inline void build_max_pyramid(Reference* ref) {
  ref->max_inv.resize(kMaxInvLevels);
  ref->max_inv_width.resize(kMaxInvLevels);
  int w = ref->color.width, h = ref->color.height;
  const double* inv = ref->inv_depth.data();
  const uint8_t* translucent = ref->translucent.data();
  for (int level = 0; level < kMaxInvLevels; ++level) {
    std::vector<double>* dst = &ref->max_inv[static_cast<size_t>(level)];
    if (level == 0) {
      max_of_blocks(
          w, h, [&](size_t i) { return translucent[i] ? kTranslucentMark : inv[i]; }, dst);
    } else {
      const double* src = ref->max_inv[static_cast<size_t>(level) - 1].data();
      max_of_blocks(
          w, h, [src](size_t i) { return src[i]; }, dst);
    }
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    ref->max_inv_width[static_cast<size_t>(level)] = w;
  }
}

// Fills inv_depth, translucent and the pyramid from depth_code and color, with the depth
// mapping of the reference's camera and the stream's bounds, background and depth bits.
// code_to_inv_depth is taken from a table of every code's value when the frame has more pixels
// than there are codes: the same function of the same code, so the same bits.
inline void finish_reference(const Aabb& bounds, const Rgb8& background, int depth_bits,
                             Reference* ref) {
  const DepthMapping m = depth_mapping_for(ref->camera, bounds, depth_bits);
  const size_t n = ref->depth_code.size();
  ref->inv_depth.resize(n);
  ref->translucent.resize(n);
  const size_t codes = static_cast<size_t>(m.max_code) + 1;
  if (n > codes) {
    std::vector<double> table(codes);
    for (size_t c = 0; c < codes; ++c) table[c] = code_to_inv_depth(m, static_cast<uint16_t>(c));
    for (size_t i = 0; i < n; ++i) {
      const uint16_t c = ref->depth_code[i];
      ref->inv_depth[i] = c < codes ? table[c] : code_to_inv_depth(m, c);
    }
  } else {
    for (size_t i = 0; i < n; ++i) ref->inv_depth[i] = code_to_inv_depth(m, ref->depth_code[i]);
  }
  for (size_t i = 0; i < n; ++i)
    ref->translucent[i] = ref->depth_code[i] == 0 && ref->color.pixels[i] != background;
  build_max_pyramid(ref);
}

// finish_reference's result with its rows split over `rows` (a decoder's I-frames and the
// P-frames it keeps; serial, this was 11 M instructions a 512 x 512 frame). A band of kRowBand
// rows fills its inverse depths and translucent flags, then the blocks of the first
// kBandLevels pyramid levels that lie within it: band starts are multiples of kRowBand, so each
// of those levels' block rows reads only rows the same band has just written. The rest of the
// pyramid (a 64th of the frame and less) follows on the calling thread. The same values as
// finish_reference's, bit for bit: the same function of each pixel, the same fold per block.
inline constexpr int kBandLevels = 3;  // 2^kBandLevels rows: a band's height
static_assert(kRowBand % (1 << kBandLevels) == 0 && kBandLevels <= kMaxInvLevels);

inline void finish_reference(const Aabb& bounds, const Rgb8& background, int depth_bits,
                             Reference* ref, const RowRunner& rows) {
  const DepthMapping m = depth_mapping_for(ref->camera, bounds, depth_bits);
  const int w = ref->color.width, h = ref->color.height;
  const size_t n = ref->depth_code.size();
  ref->inv_depth.resize(n);
  ref->translucent.resize(n);
  const size_t codes = static_cast<size_t>(m.max_code) + 1;
  std::vector<double> table;
  if (n > codes) {
    table.resize(codes);
    for (size_t c = 0; c < codes; ++c) table[c] = code_to_inv_depth(m, static_cast<uint16_t>(c));
  }
  ref->max_inv.resize(kMaxInvLevels);
  ref->max_inv_width.resize(kMaxInvLevels);
  int lw[kMaxInvLevels + 1], lh[kMaxInvLevels + 1];  // level L's source size
  lw[0] = w;
  lh[0] = h;
  for (int level = 0; level < kMaxInvLevels; ++level) {
    lw[level + 1] = (lw[level] + 1) / 2;
    lh[level + 1] = (lh[level] + 1) / 2;
    ref->max_inv[static_cast<size_t>(level)].resize(static_cast<size_t>(lw[level + 1]) *
                                                    lh[level + 1]);
    ref->max_inv_width[static_cast<size_t>(level)] = lw[level + 1];
  }
  const uint16_t* code = ref->depth_code.data();
  const Rgb8* color = ref->color.pixels.data();
  double* inv = ref->inv_depth.data();
  uint8_t* translucent = ref->translucent.data();
  parallel_rows(h, rows, [&](int y0, int y1) {
    const size_t begin = static_cast<size_t>(y0) * w, end = static_cast<size_t>(y1) * w;
    if (!table.empty()) {
      for (size_t i = begin; i < end; ++i)
        inv[i] = code[i] < codes ? table[code[i]] : code_to_inv_depth(m, code[i]);
    } else {
      for (size_t i = begin; i < end; ++i) inv[i] = code_to_inv_depth(m, code[i]);
    }
    for (size_t i = begin; i < end; ++i) translucent[i] = code[i] == 0 && color[i] != background;
    int sy0 = y0, sy1 = y1;  // the band's rows of the level's source
    for (int level = 0; level < kBandLevels; ++level) {
      const int by0 = sy0 / 2, by1 = (sy1 + 1) / 2;
      double* dst = ref->max_inv[static_cast<size_t>(level)].data();
      if (level == 0) {
        max_of_block_rows(
            w, h, [&](size_t i) { return translucent[i] ? kTranslucentMark : inv[i]; }, by0, by1,
            dst);
      } else {
        const double* src = ref->max_inv[static_cast<size_t>(level) - 1].data();
        max_of_block_rows(
            lw[level], lh[level], [src](size_t i) { return src[i]; }, by0, by1, dst);
      }
      sy0 = by0;
      sy1 = by1;
    }
  });
  for (int level = kBandLevels; level < kMaxInvLevels; ++level) {
    const double* src = ref->max_inv[static_cast<size_t>(level) - 1].data();
    max_of_blocks(
        lw[level], lh[level], [src](size_t i) { return src[i]; },
        &ref->max_inv[static_cast<size_t>(level)]);
  }
}

}  // namespace ibrac
