// What the coders of a frame record leave in the encoder's own frames, made without coding:
// for the video transports (video_stream_encoder.h), which send the frame IBRAC built through a
// video codec and never its record (EncoderConfig::code_records false). With near 0 every coder
// of bitstream.md 5.3-5.6 reproduces its input, so its only effects on the encoder's side are
// the ones below; uncoded_frame_test.cpp checks them against the coders bit for bit, frame by
// frame, on streams of every kind (I-frames, P-frames, derived references, marked pixels, a
// frame's own depth).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "base/image.h"
#include "decoder/residual_codec.h"

namespace ibrac {

// code_residual(near 0) on the encoder's side: each residual pixel gets its true color (and,
// when the frame codes depth, its true depth code) and becomes known.
inline void fill_residual_uncoded(ResidualFrame& f, const std::vector<uint32_t>& pixels,
                                  const std::vector<Rgb8>& true_color,
                                  const std::vector<uint16_t>& true_depth) {
  std::vector<Rgb8>& color = *f.color;
  std::vector<uint8_t>& known = *f.known;
  for (size_t k = 0; k < pixels.size(); ++k) {
    color[pixels[k]] = true_color[k];
    known[pixels[k]] = 1;
  }
  if (f.depth_code)
    for (size_t k = 0; k < pixels.size(); ++k) (*f.depth_code)[pixels[k]] = true_depth[k];
}

// code_residual_view_flags on the encoder's side (5.6): a flag is 1 or 0, and 0 wherever the
// pixel's depth code is 0 (background and translucent pixels carry no flag).
inline void settle_residual_view_flags(std::span<const uint32_t> pixels, const uint16_t* depth,
                                       uint8_t* flags) {
  for (uint32_t i : pixels) flags[i] = depth[i] != 0 && flags[i] != 0 ? 1 : 0;
}

// code_view_flags (an I-frame's plane) on the encoder's side: the same over all n pixels.
inline void settle_view_flags(size_t n, const uint16_t* depth, uint8_t* flags) {
  for (size_t i = 0; i < n; ++i) flags[i] = depth[i] != 0 && flags[i] != 0 ? 1 : 0;
}

}  // namespace ibrac
