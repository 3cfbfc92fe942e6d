// R_I over several references (docs/bitstream.md section 6.7, version 2): the walk of section
// 6.0-6.6 runs against each reference on its own, and the per-pixel results combine by one
// conservative rule. A definite class is a proof by one reference (a hit: a surface where the
// ray crosses the reference's; a miss: the ray passes in front of everything along its whole
// extent); a possible hit proves nothing. One proof decides, unless another contradicts it,
// and a contradiction is rendered: so each reference only settles pixels the others could not,
// and no pixel gets a class that no reference of the list gives it.
#pragma once

#include <span>

#include "base/camera.h"
#include "decoder/epipolar_walk.h"
#include "decoder/parallel_rows.h"
#include "decoder/reference.h"

namespace ibrac {

// Section 6.7 for one pixel: `walks[k]` is the walk against the k-th reference of the frame's
// list (its order in the record). A definite hit when some reference gives one, none gives a
// definite miss, and every definite hit's inverse view depth agrees with the first's within the
// tolerance: the first hit's color and depth. A definite miss when some reference gives one and
// none gives a hit.
// Otherwise a possible hit, with the first hit's estimate, or else the first estimate of any
// reference (a depth-jump crossing); its reason is kReferencesDisagree when a hit was
// contradicted, else the first possible hit's reason.
WalkResult combine_walks(std::span<const WalkResult> walks, double tolerance);

// Section 6.7's walk against one reference of a frame's list: extract(), then its
// view-dependent pixels (view_dependent.h, 6.8) and its magnification limit (magnification.h,
// 6.9). It depends on the reference, the header's parameters and the camera only, so a decoder
// may run it before the frame's record arrives (Decoder::predict).
void extract_one(const Reference& ref, const WalkParams& params, const Camera& camera,
                 const RowRunner& rows, Extraction* out);

// Combines extract_one's results by combine_walks: *first holds the walk against the list's
// first reference and becomes the combination; `more` are the walks against the others, in the
// list's order. No `more`: *first unchanged.
void combine_extractions(std::span<const Extraction* const> more, double tolerance,
                         Extraction* first);
// The same, combine_walks called for every pixel: the oracle of combine_extractions, whose
// two-reference path calls it only where the first walk's result does not stand (tested bit for
// bit, multi_reference_test.cpp).
void combine_extractions_plain(std::span<const Extraction* const> more, double tolerance,
                               Extraction* first);

// extract() against every reference of `refs` (at least one), each followed by its
// view-dependent pixels (view_dependent.h, section 6.8) and its magnification limit
// (magnification.h, 6.9), combined per pixel by combine_walks. With one reference it is
// extract(), 6.8 and 6.9 alone.
void extract_multi(std::span<const Reference* const> refs, const WalkParams& params,
                   const Camera& camera, const RowRunner& rows, Extraction* out);

}  // namespace ibrac
