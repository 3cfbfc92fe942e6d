// The --stats line of `ibrac encode`, both transports: the keys and decimals of
// encoder/frame_stats_writer.h, which the server's frame messages and decode --stats share.
#pragma once

#include "encoder/encoder.h"
#include "encoder/frame_stats_writer.h"

namespace ibrac::cli {

// What the encoder measured, the possible hits by reason, and with --psnr the PSNR against a
// full render. The video transports add their own keys to the line.
inline StatsLine encode_stats_line(const FrameStats& s, double rendered_fraction, bool with_psnr,
                                   double psnr_db, double full_render_ms) {
  StatsLine line;
  write_frame_stats(s, rendered_fraction, line);
  write_reason_counts(s, line);
  write_reference_stats(s, line);
  if (with_psnr) write_psnr(psnr_db, full_render_ms, line);
  return line;
}

}  // namespace ibrac::cli
