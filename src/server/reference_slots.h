// Which of the references a client holds a frame is predicted from, and which one a new
// reference replaces (issue 9: P-frames from two references in `serve`, reference reuse).
//
// The server's IBRAC stream keeps up to the sequence header's max_references references, the
// same ones the client's decoder holds in the same slots (every reference reaches the client as
// an I-frame before a P-frame names it). For each camera, choose_references
// (decoder/reference_choice.h, where the client's decoder applies the same rule) names the
// nearest held references within --max-angle (the Encoder may then leave the second out:
// --second-reference, encoder/second_reference.h); a new reference is due only when even the
// nearest is beyond it, so a camera that comes back near a reference the client still holds reuses
// it instead of a full render; a new reference goes into an empty slot, else replaces the one
// farthest from its camera.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "base/camera.h"
#include "decoder/reference_choice.h"

namespace ibrac::server {

// The slot a new reference for `camera` goes into: the first empty one, else the one whose
// reference is farthest from `camera` (ties: the lower slot). `held` is not empty.
uint8_t slot_for_new_reference(std::span<const Camera* const> held, const Camera& camera,
                               const Vec3& center);

}  // namespace ibrac::server
