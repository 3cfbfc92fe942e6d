// References placed ahead of the motion, for a camera path known in advance (`ibrac encode
// --transport av1|vp9|h264 --reference-placement centered`). The plain policy takes a reference
// at the frame that needs one, so the frames it serves all lie on one side of it and R_I's
// error grows up to --max-angle. Placing each reference in the middle of the frames it serves
// lets them lie up to --max-angle on either side: about half the references, so half the full
// renders, for the same distance from a reference. Only the video transports can do it: their
// references never travel, so the server may render one before the frames that precede it.
#pragma once

#include <cstddef>
#include <cstdint>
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

// Two references around each window, for the .ibrac stream (`ibrac encode --references 2`;
// docs/bitstream.md 3.4 and 6.7, version 2). The path's frames r0 = 0 < r1 < ... < rm = last
// are references; each frame between two of them is predicted from both, nearer first, so
// that what one does not see (a disocclusion, a part outside its view) the other mostly does.
// Each reference after the first is coded as a hidden I-frame before the frames it serves, and
// shown at its own frame by a P-frame from it alone, which R_I's own-camera rule (6.0) makes an
// exact copy at the cost of a record header.

// The reference frames: greedily, each the last frame within 2 * `max_angle` of the one
// before (view_change_degrees), so that every frame between them is about `max_angle` or less
// from the nearer; at least one frame apart. `max_angle` <= 0: the first and the last frame.
std::vector<size_t> place_references_around(const std::vector<Camera>& cameras, const Vec3& center,
                                            double max_angle);

struct CodingStep {
  enum class Kind : uint8_t { kReference, kHiddenReference, kPredicted };
  Kind kind = Kind::kPredicted;
  size_t frame = 0;            // display index: the camera, and the frame number
  uint8_t slot = 0;            // references: the slot it is stored in
  std::vector<uint8_t> slots;  // P-frames: the references, in the record's order
};

// The stream order for `references` (from place_references_around) over `frame_count` frames:
// the first reference displayed into slot 0; then for each window, the next reference hidden
// into the other slot, the frames between from both slots (the reference nearer in
// view_change_degrees first, the earlier on a tie), and the next reference's own frame from
// its slot alone.
std::vector<CodingStep> two_reference_order(const std::vector<Camera>& cameras, const Vec3& center,
                                            const std::vector<size_t>& references);

}  // namespace ibrac
