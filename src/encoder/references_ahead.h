// References placed ahead of the motion, for a camera path known in advance (`ibrac encode
// --transport av1|vp9|h264 --reference-placement centered`). The plain policy takes a reference
// at the frame that needs one, so the frames it serves all lie on one side of it and R_I's
// error grows up to --max-angle. Placing each reference in the middle of the frames it serves
// lets them lie up to --max-angle on either side: about half the references, so half the full
// renders, for the same distance from a reference. Only the video transports can do it: their
// references never travel, so the server may render one before the frames that precede it.
#pragma once

#include <cstddef>
#include <vector>

#include "base/camera.h"
#include "base/vec3.h"

namespace ibrac {

// --max-angle of `encode` with centered references when none is given. Measured on
// brainsmall.den, orbit, 120 frames, AV1 (docs/results.md, "references placed ahead"): at 4
// degrees on either side R_M ray-casts 20.9% of the pixels and the frames are 1 dB better than
// with references 6 degrees behind (26.1%), for a BD-rate of +10% against SVT-AV1 on the full
// renders (the video alone) instead of +35%; 6 degrees centered ray-casts 16% at 0.3 dB below
// 6 behind.
inline constexpr double kCenteredMaxAngle = 4.0;

struct PlacedReference {
  size_t first_frame = 0;      // the first frame predicted from this reference
  size_t reference_frame = 0;  // the frame whose camera the reference is rendered for
  size_t last_frame = 0;       // the last frame it serves (inclusive)
};

// Splits the path into consecutive windows that cover every frame once, greedily: each window's
// reference is the latest frame that is within `max_angle` degrees (view_change_degrees from
// the reference to the frame, as the Encoder's policy measures it) of every frame from the
// window's first up to it, and the window runs on while frames stay within `max_angle` of it.
// `max_angle` <= 0 (the policy's "off") gives no windows: references as the plain policy takes
// them.
std::vector<PlacedReference> place_references_centered(const std::vector<Camera>& cameras,
                                                       const Vec3& center, double max_angle);

}  // namespace ibrac
