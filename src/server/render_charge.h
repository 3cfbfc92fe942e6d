// What one encode costs its session in the FairScheduler (fair_scheduler.h): render work counted
// in pixels, the unit being one pixel ray-cast by R_M. Not time: a session's wall time grows
// with whatever else the machine runs (other processes, the other sessions' encodes beside it
// on the shared arena), and its worker thread's CPU clock misses the arena threads that do
// most of an encode's work. Pixels are what the session asked for, whatever the load.
//
// The weights, per pixel, against a pixel of a full render, from `ibrac encode --stats` at
// 512x512 on the orbit (24 frames; docs/results.md, "Load and faults"): a possible hit that a
// P-frame ray-casts costs about 3 average pixels (they are the silhouettes, depth jumps and
// long rays: 2.9x on builtin:volume, 3.6x on builtin:mesh), R_I's warp of a pixel 0.02-0.08 of
// one, and AV1's encode and decode of a frame 0.02 of one per pixel. So a volume P-frame at 2%
// possible hits is charged 0.11 of an I-frame (measured 0.08), a mesh one at 1.2% 0.09
// (measured 0.12).
#pragma once

#include <cstddef>

#include "server/session_stream.h"

namespace ibrac::server {

inline constexpr double kPossibleHitCharge = 3.0;
inline constexpr double kRiPixelCharge = 0.05;
inline constexpr double kVideoPixelCharge = 0.02;

// `frame` of a `width` x `height` stream: its R_M pixels (a P-frame's weighted as possible
// hits), R_I's for a P-frame, the codec's for a video frame. A P-frame that came with a full
// render (a reference placed ahead, rendered_fraction 1) is charged as the render; one that
// came with part of one (reference_fraction: the rows the idle cores left) as those rows and
// its own possible hits.
inline double frame_charge(const SessionFrame& frame, int width, int height) {
  const double pixels = static_cast<double>(width) * static_cast<double>(height);
  double charge = frame.rendered_fraction * pixels;
  if (frame.stats.type == FrameType::kPredicted && frame.rendered_fraction < 1) {
    const double reference = frame.reference_fraction * pixels;
    charge = reference + kPossibleHitCharge * (charge - reference) + kRiPixelCharge * pixels;
  }
  if (frame.kind == FrameKind::kVideo) charge += kVideoPixelCharge * pixels;
  return charge;
}

// A reference rendered in the background: every pixel by R_M.
inline double reference_charge(int width, int height) {
  return static_cast<double>(width) * static_cast<double>(height);
}

// A slice copied out of a volume (docs/protocol.md 4.5): a memory copy, charged as R_I's
// weight per value, so that a slider dragged without end does not run for free.
inline double slice_charge(size_t values) {
  return kRiPixelCharge * static_cast<double>(values);
}

}  // namespace ibrac::server
