// One JSON object per line and frame: the --stats files of encode and decode.
#pragma once

#include <cstdio>
#include <string>

#include "encoder/encoder.h"

namespace ibrac::cli {

inline std::string encode_stats_json(const FrameStats& s, bool with_psnr, double psnr_db,
                                     double full_render_ms) {
  char buf[640];
  int n = std::snprintf(
      buf, sizeof buf,
      "{\"frame\":%u,\"type\":\"%s\",\"bytes\":%zu,\"bpp\":%.6f,\"residual_fraction\":%.6f,"
      "\"residual_pixels\":%u,\"encode_ms\":%.3f,\"ri_ms\":%.3f,\"rm_ms\":%.3f,"
      "\"entropy_ms\":%.3f",
      s.frame, frame_type_name(s.type), s.bytes, s.bpp, s.residual_fraction, s.residual_pixels,
      s.encode_ms, s.ri_ms, s.rm_ms, s.entropy_ms);
  std::string out(buf, static_cast<size_t>(n));
  for (int r = 1; r < kPossibleReasonCount; ++r) {
    n = std::snprintf(buf, sizeof buf, ",\"%s\":%u",
                      possible_reason_name(static_cast<PossibleReason>(r)), s.reasons[r]);
    out.append(buf, static_cast<size_t>(n));
  }
  // rendered_fraction: R_M ray-cast this share (1 for I-frames)
  n = std::snprintf(buf, sizeof buf, ",\"rendered_fraction\":%.6f", s.residual_fraction);
  out.append(buf, static_cast<size_t>(n));
  if (with_psnr) {
    // JSON has no infinity: an exact frame (an I-frame) reports null.
    if (psnr_db > 1e9)
      n = std::snprintf(buf, sizeof buf, ",\"psnr_db\":null,\"full_render_ms\":%.3f",
                        full_render_ms);
    else
      n = std::snprintf(buf, sizeof buf, ",\"psnr_db\":%.4f,\"full_render_ms\":%.3f", psnr_db,
                        full_render_ms);
    out.append(buf, static_cast<size_t>(n));
  }
  out += "}";
  return out;
}

}  // namespace ibrac::cli
