// Which of the references a client holds a frame is predicted from, and which one a new
// reference replaces (issue 9: P-frames from two references in `serve`, reference reuse).
//
// The server's IBRAC stream keeps up to the sequence header's max_references references, the
// same ones the client's decoder holds in the same slots (every reference reaches the client as
// an I-frame before a P-frame names it). For each camera:
// - the nearest held reference (view_change_degrees, encoder.h) comes first, since between
//   agreeing hits the first decides and the nearest resamples least (bitstream.md 6.7);
// - the next nearest follow, up to `max_use`, when they too lie within --max-angle: a second
//   reference on the other side of the motion covers the first's disocclusions;
// - a new reference is due only when even the nearest is beyond --max-angle, so a camera that
//   comes back near a reference the client still holds reuses it instead of a full render;
// - a new reference goes into an empty slot, else replaces the one farthest from its camera.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "base/camera.h"

namespace ibrac::server {

struct ReferenceChoice {
  std::vector<uint8_t> slots;      // nearest first; empty when no reference is held
  double nearest_degrees = 0;      // the view change from the first of them
  bool new_reference_due = false;  // even the nearest is beyond max_angle (> 0)
};

// `held[s]`: the camera of the reference in slot s, null for an empty slot. max_angle 0: no
// limit by angle (the reference policy's --max-angle off); max_use >= 1.
ReferenceChoice choose_references(std::span<const Camera* const> held, const Camera& camera,
                                  const Vec3& center, double max_angle, int max_use);

// The slot a new reference for `camera` goes into: the first empty one, else the one whose
// reference is farthest from `camera` (ties: the lower slot). `held` is not empty.
uint8_t slot_for_new_reference(std::span<const Camera* const> held, const Camera& camera,
                               const Vec3& center);

}  // namespace ibrac::server
