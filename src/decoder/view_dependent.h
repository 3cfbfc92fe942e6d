// View-dependent pixels (docs/bitstream.md 5.6 and 6.8, version 2): a reference may carry a
// plane that marks the pixels whose color depends on the view direction more than a warp can
// follow (a mirror's image of another surface, a strong specular highlight). R_I makes every
// definite hit that would take its color from a marked pixel a possible hit, so the server
// renders it; the plane costs about a hundredth of a bit per surface pixel of a reference.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "base/camera.h"
#include "decoder/epipolar_walk.h"
#include "decoder/range_coder.h"
#include "decoder/reference.h"

namespace ibrac {

// Contexts of the plane's bits: the flags of the left and the upper pixel (0 where absent).
struct ViewFlagModels {
  Prob flag[4];
};

// One pixel's flag (section 5.6), in the context of its left and upper neighbours in `flags`.
template <class C>
void code_view_flag(C& c, ViewFlagModels& m, int width, size_t i, uint8_t* flags) {
  const size_t x = i % static_cast<size_t>(width);
  const int w = x > 0 && flags[i - 1] ? 1 : 0;
  const int n = i >= static_cast<size_t>(width) && flags[i - width] ? 1 : 0;
  flags[i] = static_cast<uint8_t>(c.bit(m.flag[w + 2 * n], flags[i] ? 1 : 0));
}

// An I-frame's plane (section 5.6): a flag for every pixel with a non-zero depth code, in scan
// order, after the pixels of 5.3. The decoder's `flags` must be zero on entry.
template <class C>
void code_view_flags(C& c, int width, int height, const uint16_t* depth, uint8_t* flags) {
  ViewFlagModels m;
  const size_t n = static_cast<size_t>(width) * static_cast<size_t>(height);
  for (size_t i = 0; i < n; ++i) {
    if (depth[i] != 0)
      code_view_flag(c, m, width, i, flags);
    else
      flags[i] = 0;
  }
}

// A stored P-frame's plane (section 5.6): a flag for each possible hit (`pixels`, scan order)
// whose depth code is non-zero, after the residual of 5.4; every other pixel's is 0.
template <class C>
void code_residual_view_flags(C& c, int width, std::span<const uint32_t> pixels,
                              const uint16_t* depth, uint8_t* flags) {
  ViewFlagModels m;
  for (uint32_t i : pixels) {
    if (depth[i] != 0)
      code_view_flag(c, m, width, i, flags);
    else
      flags[i] = 0;
  }
}

// True when some pixel of the plane is marked (an empty plane marks none).
bool any_view_dependent(const Reference& ref);

// Section 6.8 for one reference's extraction `ex` (from extract() against `ref` for `camera`):
// each definite hit whose estimate projects into the reference next to a marked pixel (one of
// the four 6.6 interpolates from) becomes a possible hit with its estimate, reason
// kViewDependent; possible_hits is rebuilt. Nothing changes when the reference marks no pixel
// or `camera` is the reference's own (6.0).
void apply_view_dependent(const Reference& ref, const Camera& camera, Extraction* ex);

// For tests: whether 6.8 turns the definite hit at pixel (x, y) of `camera`, with estimated
// view depth `depth`, into a possible hit.
bool view_dependent_hit(const Reference& ref, const ReferenceProjection& proj, const Camera& camera,
                        int x, int y, double depth);

}  // namespace ibrac
