// PredictedFrame: the state both sides build for a P-frame before its residual is coded: R_I's
// extraction, which pixels are known, and (for a frame kept as a reference) the depth codes of
// the extracted pixels. Encoder and decoder call the same prepare_predicted_frame() so that the
// residual models see identical inputs (paper Eqs. 4-6: I_D = I_E u I_R).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <utility>
#include <vector>

#include "decoder/bitstream.h"
#include "decoder/depth_mapping.h"
#include "decoder/epipolar_walk.h"
#include "decoder/multi_reference.h"
#include "decoder/parallel_rows.h"
#include "decoder/possible_hits.h"
#include "decoder/reference.h"
#include "decoder/residual_codec.h"

namespace ibrac {

struct PredictedFrame {
  Extraction extraction;
  std::vector<uint8_t> known;
  std::vector<uint16_t> depth_code;     // derived depth codes (only when with_depth)
  std::vector<uint16_t> estimate_code;  // quantized R_I estimate at possible hits
  // At each possible hit, which neighbours the residual will know when it reaches the pixel
  // (ResidualFrame::known_neighbours); unspecified elsewhere.
  std::vector<uint8_t> known_neighbours;
  bool with_depth = false;
  DepthMapping mapping;
  // The derived reference's view-dependent plane (section 5.6): flags of possible hits, 0
  // elsewhere; empty when the frame carries none.
  std::vector<uint8_t> view_dependent;

  ResidualFrame residual_frame(const Rgb8& background) {
    ResidualFrame f;
    f.width = extraction.width;
    f.height = extraction.height;
    f.background = background;
    f.color = &extraction.color.pixels;
    f.known = &known;
    f.has_estimate = &extraction.has_estimate;
    f.estimate_depth_code = &estimate_code;
    f.depth_code = with_depth ? &depth_code : nullptr;
    f.max_depth_code = mapping.max_code;
    f.known_neighbours = &known_neighbours;
    return f;
  }
};

// The rest of prepare_predicted_frame once out->extraction holds R_I's result for `camera`
// (extract_multi's, or the same combined from walks a decoder ran ahead: Decoder::predict): the
// plain definition, one array at a time (the twin finish_predicted_frame is tested against).
inline void finish_predicted_frame_plain(const WalkParams& params, const Camera& camera,
                                         bool with_depth, PredictedFrame* out) {
  const Extraction& ex = out->extraction;
  const size_t n = ex.cls.size();
  out->known.assign(n, 0);
  for (size_t i = 0; i < n; ++i) out->known[i] = ex.cls[i] != PixelClass::kPossibleHit;
  out->with_depth = with_depth;
  out->mapping = depth_mapping_for(camera, params.bounds, params.depth_bits);
  out->depth_code.assign(n, 0);
  out->estimate_code.assign(n, 0);
  out->known_neighbours.assign(n, 0);
  const int w = ex.width, h = ex.height;
  for (size_t i = 0; i < n; ++i)
    if (ex.cls[i] == PixelClass::kPossibleHit)
      out->known_neighbours[i] =
          known_neighbour_mask(w, h, static_cast<int>(i % w), static_cast<int>(i / w),
                               [&](size_t q) { return out->known[q] != 0; });
  if (!with_depth) return;
  for (size_t i = 0; i < n; ++i) {
    if (!ex.has_estimate[i]) continue;
    const uint16_t q = quantize_depth(out->mapping, ex.depth[i]);
    if (ex.cls[i] == PixelClass::kDefiniteHit)
      out->depth_code[i] = q;
    else
      out->estimate_code[i] = q;
  }
}

// known[i] = cls[i] != kPossibleHit for i in [begin, end), eight pixels a word at a time: a byte
// of word ^ 0x02..02 is zero exactly where its class is kPossibleHit, and ((x & 0x7f) + 0x7f) | x
// has bit 7 set exactly where byte x is not zero (no carry leaves a byte). A pixel at a time the
// loop was nine instructions a pixel, the compiler leaving it scalar. on_possible_hit(i) is
// called for each possible hit, in scan order, from the same pass (for_each_possible_hit's).
template <class OnPossibleHit>
void known_of_classes(const PixelClass* cls, size_t begin, size_t end, uint8_t* known,
                      OnPossibleHit&& on_possible_hit) {
  static_assert(sizeof(PixelClass) == 1);
  constexpr uint64_t kLow7 = 0x7f7f7f7f7f7f7f7full, kHigh = 0x8080808080808080ull;
  constexpr uint64_t kPossible = 0x0202020202020202ull;
  static_assert(static_cast<uint8_t>(PixelClass::kPossibleHit) == 2);
  size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    uint64_t word;
    std::memcpy(&word, cls + i, sizeof word);
    const uint64_t x = word ^ kPossible;
    const uint64_t k = ((((x & kLow7) + kLow7) | x) & kHigh) >> 7;
    std::memcpy(known + i, &k, sizeof k);
    if ((word & kPossible) == 0) continue;  // no possible hit among the eight
    for (size_t j = i; j < i + 8; ++j)
      if (cls[j] == PixelClass::kPossibleHit) on_possible_hit(j);
  }
  for (; i < end; ++i) {
    known[i] = cls[i] != PixelClass::kPossibleHit;
    if (cls[i] == PixelClass::kPossibleHit) on_possible_hit(i);
  }
}

inline void known_of_classes(const PixelClass* cls, size_t begin, size_t end, uint8_t* known) {
  known_of_classes(cls, begin, end, known, [](size_t) {});
}

// finish_predicted_frame_plain's result with its rows split over `rows` as R_I's are (each
// pixel's three values depend on that pixel alone), each band's rows passed over while they are
// in its thread's cache, the arrays sized rather than filled first. The plain one ran on the
// decoding thread: a twentieth of a P-frame's instructions, serial. Without depth (a frame not
// kept as a reference) depth_code and estimate_code are sized but not written: nothing reads
// them then (residual_frame() names no depth codes, and only a kept frame's view-dependent flags
// are decoded), and zeroing their 4 bytes a pixel was most of this function's time.
inline void finish_predicted_frame(const WalkParams& params, const Camera& camera, bool with_depth,
                                   const RowRunner& rows, PredictedFrame* out) {
  const Extraction& ex = out->extraction;
  const size_t n = ex.cls.size();
  out->known.resize(n);
  out->with_depth = with_depth;
  out->mapping = depth_mapping_for(camera, params.bounds, params.depth_bits);
  out->depth_code.resize(n);
  out->estimate_code.resize(n);
  out->known_neighbours.resize(n);
  const DepthMapping& m = out->mapping;
  const PixelClass* cls = ex.cls.data();
  const uint8_t* has_estimate = ex.has_estimate.data();
  const double* depth = ex.depth.data();
  uint8_t* known = out->known.data();
  uint16_t* depth_code = out->depth_code.data();
  uint16_t* estimate_code = out->estimate_code.data();
  uint8_t* known_neighbours = out->known_neighbours.data();
  const int width = ex.width, height = ex.height;
  const size_t w = static_cast<size_t>(ex.width);
  parallel_rows(ex.height, rows, [&](int y0, int y1) {
    const size_t begin = static_cast<size_t>(y0) * w, end = static_cast<size_t>(y1) * w;
    // `known` a word at a time, with the neighbour bits of the possible hits met on the way,
    // from the classes, not `known`: a neighbour in the next band may not be known yet.
    const auto known_at_start = [cls](size_t q) { return cls[q] != PixelClass::kPossibleHit; };
    for (int y = y0; y < y1; ++y) {
      const size_t row = static_cast<size_t>(y) * w;
      const bool inner_row = y > 0 && y + 1 < height;
      known_of_classes(cls, row, row + w, known, [&](size_t i) {
        const int x = static_cast<int>(i - row);
        if (inner_row && x > 0 && x + 1 < width) {
          // Inside the frame: the causal four, and the later four known from the start.
          known_neighbours[i] = static_cast<uint8_t>(0x0fu | unsigned{known_at_start(i + 1)} << 4 |
                                                     unsigned{known_at_start(i + w - 1)} << 5 |
                                                     unsigned{known_at_start(i + w)} << 6 |
                                                     unsigned{known_at_start(i + w + 1)} << 7);
        } else {
          known_neighbours[i] = known_neighbour_mask(width, height, x, y, known_at_start);
        }
      });
    }
    if (!with_depth) return;
    // Fills (memset), then the pixels with an estimate, as the plain definition does.
    std::fill(depth_code + begin, depth_code + end, uint16_t{0});
    std::fill(estimate_code + begin, estimate_code + end, uint16_t{0});
    for (size_t i = begin; i < end; ++i) {
      if (!has_estimate[i]) continue;
      const uint16_t q = quantize_depth(m, depth[i]);
      if (cls[i] == PixelClass::kDefiniteHit)
        depth_code[i] = q;
      else
        estimate_code[i] = q;
    }
  });
}

// `refs` are the frame's references in the order the record names them (section 6.7).
inline void prepare_predicted_frame(std::span<const Reference* const> refs,
                                    const WalkParams& params, const Camera& camera, bool with_depth,
                                    const RowRunner& rows, PredictedFrame* out) {
  extract_multi(refs, params, camera, rows, &out->extraction);
  finish_predicted_frame(params, camera, with_depth, rows, out);
}

inline void prepare_predicted_frame(const Reference& ref, const WalkParams& params,
                                    const Camera& camera, bool with_depth, const RowRunner& rows,
                                    PredictedFrame* out) {
  const Reference* refs[1] = {&ref};
  prepare_predicted_frame(refs, params, camera, with_depth, rows, out);
}

inline WalkParams walk_params_of(const SequenceHeader& h) {
  return {h.bounds, h.tolerance, h.background, h.depth_bits, h.magnification};
}

// The derived frame as a reference for later frames, into *r, whose storage is reused (a
// decoder recycles the reference a slot drops).
inline void derive_reference(const PredictedFrame& f, uint32_t frame_number, const Camera& camera,
                             const WalkParams& params, Reference* r) {
  r->frame_number = frame_number;
  r->camera = camera;
  r->color = f.extraction.color;
  r->depth_code = f.depth_code;
  r->view_dependent = f.view_dependent;
  finish_reference(params.bounds, params.background, params.depth_bits, r);
}

// derive_reference for a frame whose buffers are not needed afterwards (a decoder's scratch
// frame): the colour, depth codes and view-dependent flags are swapped into *r instead of
// copied, and *f gets *r's old storage, which the next prepare_predicted_frame overwrites. The
// same reference as derive_reference's (tested); *f's extraction colour and depth codes are then
// unspecified. The reference is finished on `rows` (finish_reference's twin that splits rows).
inline void derive_reference_taking(PredictedFrame* f, uint32_t frame_number, const Camera& camera,
                                    const WalkParams& params, Reference* r,
                                    const RowRunner& rows = RowRunner(1)) {
  r->frame_number = frame_number;
  r->camera = camera;
  std::swap(r->color, f->extraction.color);
  std::swap(r->depth_code, f->depth_code);
  std::swap(r->view_dependent, f->view_dependent);
  finish_reference(params.bounds, params.background, params.depth_bits, r, rows);
}

inline Reference reference_from_predicted(const PredictedFrame& f, uint32_t frame_number,
                                          const Camera& camera, const WalkParams& params) {
  Reference r;
  derive_reference(f, frame_number, camera, params, &r);
  return r;
}

}  // namespace ibrac
