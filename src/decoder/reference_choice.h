// Which held references a P-frame of `serve` is predicted from (docs/protocol.md 5.3). The
// server's rule, on the decoder side because the client's decoder applies it too: to walk a view
// ahead of its record (Decoder::predict), it guesses the references the server will name.
// - the nearest held reference (view_change_degrees) comes first, since between agreeing hits
//   the first decides and the nearest resamples least (bitstream.md 6.7);
// - the next nearest follow, up to `max_use`, when they too lie within max_angle: a second
//   reference on the other side of the motion covers the first's disocclusions;
// - a new reference is due only when even the nearest is beyond max_angle.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "base/camera.h"
#include "base/vec3.h"

namespace ibrac {

// P-frames of `serve` name at most this many of the held references: each one R_I walks costs
// the client's decoder a walk (in the browser that is the frame rate).
inline constexpr int kMaxServedReferencesPerFrame = 2;

struct ReferenceChoice {
  std::vector<uint8_t> slots;      // nearest first; empty when no reference is held
  double nearest_degrees = 0;      // the view change from the first of them
  bool new_reference_due = false;  // even the nearest is beyond max_angle (> 0)
};

// `held[s]`: the camera of the reference in slot s, null for an empty slot. max_angle 0: no
// limit by angle (the reference policy's --max-angle off); max_use >= 1.
ReferenceChoice choose_references(std::span<const Camera* const> held, const Camera& camera,
                                  const Vec3& center, double max_angle, int max_use);

}  // namespace ibrac
