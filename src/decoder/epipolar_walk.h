// The image-based renderer R_I (paper section 2.2; docs/paper-notes.md "Geometry" and
// "Classification").
//
// For each pixel of a new camera, its view ray is clipped to the scene's bounds and projected
// into the reference image, where it is a straight segment along which inverse depth is affine.
// walk_pixel() steps along the segment one pixel at a time on its major axis and compares the
// ray's inverse depth with the reference's, which classifies the pixel:
//   definite hit  - in front, then behind, and the reference depths at the crossing agree
//                   within the tolerance: color interpolated from the reference;
//   definite miss - in front all the way until the ray leaves the bounds inside the image;
//   possible hit  - anything else: the encoder renders it, the decoder reads it from the stream.
// The exact rules, including which samples are taken, are normative: docs/bitstream.md section
// 6 restates them, since the decoder must reproduce them bit for bit. walk_pixel() is the plain
// walk, the oracle that every faster traversal is tested against.
#pragma once

#include <cstdint>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/vec3.h"
#include "decoder/parallel_rows.h"
#include "decoder/reference.h"
#include "decoder/segment_lanes.h"

namespace ibrac {

enum class PixelClass : uint8_t { kDefiniteMiss = 0, kDefiniteHit = 1, kPossibleHit = 2 };

// Why a pixel is a possible hit; for statistics and tests only, not in the stream.
enum class PossibleReason : uint8_t {
  kNone = 0,
  kBehindAtStart,  // the first sample is already behind the reference surface
  kDepthJump,      // the crossing is at a depth discontinuity larger than the tolerance
  kLeftReference,  // the ray leaves the reference image or frustum inside the bounds
  kUnseenStart,    // the ray's first part inside the bounds is outside the reference view
  kGrazingExit,    // in front all the way, but within the tolerance of a surface at the end
  kTranslucent,    // in front all the way, over a pixel with color but no depth
  // Several references (version 2, section 6.7): one gives a definite hit, another a definite
  // miss or a hit on a surface at another depth.
  kReferencesDisagree,
  // A definite hit whose color comes from a reference pixel marked view-dependent (a mirror
  // image, a highlight; version 2, section 6.8).
  kViewDependent,
  // A definite hit whose reference is magnified beyond the stream's limit (version 2, 6.9).
  kMagnified,
};
inline constexpr int kPossibleReasonCount = 10;  // kNone included

// The reason's name in snake case ("depth_jump"): the key of its count in the per-frame stats.
constexpr const char* possible_reason_name(PossibleReason r) {
  switch (r) {
    case PossibleReason::kNone:
      return "none";
    case PossibleReason::kBehindAtStart:
      return "behind_at_start";
    case PossibleReason::kDepthJump:
      return "depth_jump";
    case PossibleReason::kLeftReference:
      return "left_reference";
    case PossibleReason::kUnseenStart:
      return "unseen_start";
    case PossibleReason::kGrazingExit:
      return "grazing_exit";
    case PossibleReason::kTranslucent:
      return "translucent";
    case PossibleReason::kReferencesDisagree:
      return "references_disagree";
    case PossibleReason::kViewDependent:
      return "view_dependent";
    case PossibleReason::kMagnified:
      return "magnified";
  }
  return "?";
}

// What R_I takes from the sequence header.
struct WalkParams {
  Aabb bounds;
  double tolerance;  // relative inverse-depth jump allowed at a crossing (section 6.5)
  Rgb8 background;
  int depth_bits = 16;
  int magnification = 0;  // section 6.9: the limit in 1/64ths (header byte 75), 0: off
};

struct WalkResult {
  PixelClass cls = PixelClass::kDefiniteMiss;
  PossibleReason reason = PossibleReason::kNone;
  bool has_estimate = false;  // color/depth hold R_I's estimate (hits, and depth-jump crossings)
  Rgb8 color;                 // background for misses
  double depth = 0;           // view depth in the new camera, when has_estimate
};

// Precomputed projection of the reference camera: h = (hx, hy, hw) = rows . (X - position),
// u = hx / hw, v = hy / hw, hw = reference view depth.
struct ReferenceProjection {
  Vec3 position, row_x, row_y, row_w;
  explicit ReferenceProjection(const Camera& c)
      : position(c.position),
        row_x(c.right * c.focal + c.forward * (0.5 * c.width)),
        row_y(c.up * (-c.focal) + c.forward * (0.5 * c.height)),
        row_w(c.forward) {}
};

// How the walk visits its samples. Both give the same result bit for bit (tested): the
// hierarchical one only skips runs of samples that a max-depth pyramid proves to be in front.
enum class Traversal : uint8_t { kPlain, kHierarchical };

// The walk for pixel (x, y) of `camera`. kPlain is the oracle.
WalkResult walk_pixel(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                      const Camera& camera, int x, int y, Traversal traversal = Traversal::kPlain);

// R_I over a whole frame: the extracted image I_E and the list of possible-hit pixels.
struct Extraction {
  int width = 0, height = 0;
  std::vector<PixelClass> cls;
  std::vector<PossibleReason> reason;
  ColorImage color;  // hits: interpolated; misses: background; possible: estimate
  std::vector<uint8_t> has_estimate;
  std::vector<double> depth;            // view depth where has_estimate, else +inf
  std::vector<uint32_t> possible_hits;  // row-major indices, scan order
};

// Runs walk_pixel on every pixel, split by rows over `rows` (plain threads, or an injected
// runner; results do not depend on the split).
void extract(const Reference& ref, const WalkParams& params, const Camera& camera,
             const RowRunner& rows, Extraction* out,
             Traversal traversal = Traversal::kHierarchical);

// extract() with a chosen set-up kernel (segment_lanes.h) instead of the fastest one: for tests,
// which run every available kernel and compare.
void extract_with_kernel(SegmentKernel kernel, const Reference& ref, const WalkParams& params,
                         const Camera& camera, const RowRunner& rows, Extraction* out,
                         Traversal traversal = Traversal::kHierarchical);

// For tests, checkasm style: one pixel's set-up (6.1 to 6.3 up to du, dv) by the plain scalar
// code, written into lane `k` of `out` (only for kWalk), and the same for pixels x0 .. x0 +
// count - 1 of row y by a lane kernel.
LaneState plain_segment_setup(const Reference& ref, const WalkParams& p, const Camera& camera,
                              int x, int y, SegmentLanes* out, int k);
void lane_segment_setup(SegmentKernel kernel, const Reference& ref, const WalkParams& p,
                        const Camera& camera, int x0, int y, int count, SegmentLanes* out);

}  // namespace ibrac
