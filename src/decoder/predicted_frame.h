// PredictedFrame: the state both sides build for a P-frame before its residual is coded: R_I's
// extraction, which pixels are known, and (for a frame kept as a reference) the depth codes of
// the extracted pixels. Encoder and decoder call the same prepare_predicted_frame() so that the
// residual models see identical inputs (paper Eqs. 4-6: I_D = I_E u I_R).
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "decoder/bitstream.h"
#include "decoder/depth_mapping.h"
#include "decoder/epipolar_walk.h"
#include "decoder/multi_reference.h"
#include "decoder/reference.h"
#include "decoder/residual_codec.h"

namespace ibrac {

struct PredictedFrame {
  Extraction extraction;
  std::vector<uint8_t> known;
  std::vector<uint16_t> depth_code;     // derived depth codes (only when with_depth)
  std::vector<uint16_t> estimate_code;  // quantized R_I estimate at possible hits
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
    return f;
  }
};

// The rest of prepare_predicted_frame once out->extraction holds R_I's result for `camera`
// (extract_multi's, or the same combined from walks a decoder ran ahead: Decoder::predict).
inline void finish_predicted_frame(const WalkParams& params, const Camera& camera, bool with_depth,
                                   PredictedFrame* out) {
  const Extraction& ex = out->extraction;
  const size_t n = ex.cls.size();
  out->known.assign(n, 0);
  for (size_t i = 0; i < n; ++i) out->known[i] = ex.cls[i] != PixelClass::kPossibleHit;
  out->with_depth = with_depth;
  out->mapping = depth_mapping_for(camera, params.bounds, params.depth_bits);
  out->depth_code.assign(n, 0);
  out->estimate_code.assign(n, 0);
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

// `refs` are the frame's references in the order the record names them (section 6.7).
inline void prepare_predicted_frame(std::span<const Reference* const> refs,
                                    const WalkParams& params, const Camera& camera, bool with_depth,
                                    const RowRunner& rows, PredictedFrame* out) {
  extract_multi(refs, params, camera, rows, &out->extraction);
  finish_predicted_frame(params, camera, with_depth, out);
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
// unspecified.
inline void derive_reference_taking(PredictedFrame* f, uint32_t frame_number, const Camera& camera,
                                    const WalkParams& params, Reference* r) {
  r->frame_number = frame_number;
  r->camera = camera;
  std::swap(r->color, f->extraction.color);
  std::swap(r->depth_code, f->depth_code);
  std::swap(r->view_dependent, f->view_dependent);
  finish_reference(params.bounds, params.background, params.depth_bits, r);
}

inline Reference reference_from_predicted(const PredictedFrame& f, uint32_t frame_number,
                                          const Camera& camera, const WalkParams& params) {
  Reference r;
  derive_reference(f, frame_number, camera, params, &r);
  return r;
}

}  // namespace ibrac
