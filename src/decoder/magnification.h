// Sharp zooms (docs/bitstream.md 6.9, version 2): where a reference is magnified in the new
// view (the camera came closer to a surface than the reference camera was, or has a longer
// focal length), one reference pixel spreads over several frame pixels and R_I's bilinear
// resampling (6.6) blurs. Above the stream's magnification limit a definite hit becomes a
// possible hit, which R_M renders sharp. The measure is the ratio of the pixel footprints of
// the two cameras at the estimated surface point: focal_N * z_R / (focal_R * t_N), z being view
// depths; it leaves out surface orientation (foreshortening), which the walk cannot see per
// pixel, and is exact for a surface facing both cameras.
#pragma once

#include <cstdint>

#include "base/camera.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"

namespace ibrac {

// Header byte 75 (section 2): 0, the rule is off; else the limit in 1/64ths, 64..255 (1 .. 3.98).
inline constexpr int kMagnificationUnit = 64;
inline constexpr int kMinMagnificationLimit = 64;
inline constexpr int kMaxMagnificationLimit = 255;

// The byte for a limit given as a ratio (0: off), rounded to the nearest 1/64; the ratio must be
// 0 or in [1, 255/64].
inline int magnification_limit_code(double ratio) {
  if (!(ratio > 0)) return 0;
  const int code = static_cast<int>(ratio * kMagnificationUnit + 0.5);
  return code < kMinMagnificationLimit   ? kMinMagnificationLimit
         : code > kMaxMagnificationLimit ? kMaxMagnificationLimit
                                         : code;
}

// True when the definite hit of pixel (x, y) of `camera` with estimated view depth `t` (6.5)
// sees `ref` magnified beyond `limit_code` (6.9). `limit_code` 0 never applies.
bool magnified_beyond(const Reference& ref, const Camera& camera, int x, int y, double t,
                      int limit_code);

// Section 6.9 over one reference's extraction (before several references combine, 6.7): each
// definite hit magnified beyond params.magnification becomes a possible hit (kMagnified) and
// keeps its estimate; possible_hits is rebuilt. Nothing changes when the rule is off or when
// `camera` is the reference's own (6.0).
void apply_magnification_limit(const Reference& ref, const WalkParams& params, const Camera& camera,
                               Extraction* ex);

}  // namespace ibrac
