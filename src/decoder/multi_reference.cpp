// Section 6.7 of docs/bitstream.md.
#include "decoder/multi_reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "base/check.h"
#include "decoder/magnification.h"
#include "decoder/possible_hits.h"
#include "decoder/view_dependent.h"

namespace ibrac {
namespace {

// 1 / view depth, 0 for an infinite depth (a translucent pixel of the reference's own view, 6.0).
double inverse_of(double depth) {
  return std::isinf(depth) ? 0.0 : 1.0 / depth;
}

bool agree(double a, double b, double tolerance) {
  return std::fabs(a - b) <= tolerance * std::max(a, b);
}

WalkResult walk_of(const Extraction& ex, size_t i) {
  WalkResult r;
  r.cls = ex.cls[i];
  r.reason = ex.reason[i];
  r.has_estimate = ex.has_estimate[i] != 0;
  r.color = ex.color.pixels[i];
  r.depth = ex.depth[i];
  return r;
}

}  // namespace

WalkResult combine_walks(std::span<const WalkResult> walks, double tolerance) {
  IBRAC_CHECK(!walks.empty());
  const WalkResult* first_hit = nullptr;
  const WalkResult* first_miss = nullptr;
  const WalkResult* first_estimate = nullptr;
  const WalkResult* first_possible = nullptr;
  bool depths_differ = false;
  for (const WalkResult& w : walks) {
    if (w.cls == PixelClass::kDefiniteMiss && !first_miss) first_miss = &w;
    if (w.cls == PixelClass::kPossibleHit && !first_possible) first_possible = &w;
    if (w.has_estimate && !first_estimate) first_estimate = &w;
    if (w.cls != PixelClass::kDefiniteHit) continue;
    if (!first_hit)
      first_hit = &w;
    else if (!agree(inverse_of(first_hit->depth), inverse_of(w.depth), tolerance))
      depths_differ = true;
  }
  const bool contradicted = first_hit && (first_miss || depths_differ);
  if (first_hit && !contradicted) return *first_hit;
  if (first_miss && !first_hit) return *first_miss;
  WalkResult out = first_hit ? *first_hit : first_estimate ? *first_estimate : walks[0];
  out.cls = PixelClass::kPossibleHit;
  out.reason = contradicted ? PossibleReason::kReferencesDisagree : first_possible->reason;
  return out;
}

void extract_one(const Reference& ref, const WalkParams& params, const Camera& camera,
                 const RowRunner& rows, Extraction* out) {
  extract(ref, params, camera, rows, out);
  apply_view_dependent(ref, camera, out);
  apply_magnification_limit(ref, params, camera, out);
}

namespace {

// combine_walks' result written over pixel i of *first.
void combine_pixel(std::span<const Extraction* const> more, double tolerance, size_t i,
                   std::vector<WalkResult>* walks, Extraction* first) {
  (*walks)[0] = walk_of(*first, i);
  for (size_t k = 0; k < more.size(); ++k) (*walks)[k + 1] = walk_of(*more[k], i);
  const WalkResult r = combine_walks(*walks, tolerance);
  first->cls[i] = r.cls;
  first->reason[i] = r.reason;
  first->color.pixels[i] = r.color;
  first->has_estimate[i] = r.has_estimate ? 1 : 0;
  first->depth[i] = r.has_estimate ? r.depth : std::numeric_limits<double>::infinity();
}

// Is combine_walks({a's walk, b's walk}) a's walk itself (section 6.7 with two references)? A
// first miss stands unless the second walk is a hit; a first hit when the second is a possible
// hit or a hit at an agreeing depth; a first possible hit when the second is one too and brings
// no estimate the first lacks (combine_walks takes the first estimate and the first reason).
bool first_stands(const Extraction& a, const Extraction& b, size_t i, double tolerance) {
  const PixelClass second = b.cls[i];
  switch (a.cls[i]) {
    case PixelClass::kDefiniteMiss:
      return second != PixelClass::kDefiniteHit;
    case PixelClass::kDefiniteHit:
      return second == PixelClass::kPossibleHit ||
             (second == PixelClass::kDefiniteHit &&
              agree(inverse_of(a.depth[i]), inverse_of(b.depth[i]), tolerance));
    case PixelClass::kPossibleHit:
      return second == PixelClass::kPossibleHit &&
             (a.has_estimate[i] != 0 || b.has_estimate[i] == 0);
  }
  return false;
}

}  // namespace

void combine_extractions_plain(std::span<const Extraction* const> more, double tolerance,
                               Extraction* first) {
  if (more.empty()) return;
  const size_t n = first->cls.size();
  std::vector<WalkResult> walks(more.size() + 1);
  for (size_t i = 0; i < n; ++i) combine_pixel(more, tolerance, i, &walks, first);
  rebuild_possible_hits(first);
}

void combine_extractions(std::span<const Extraction* const> more, double tolerance,
                         Extraction* first) {
  if (more.size() != 1) return combine_extractions_plain(more, tolerance, first);
  // Two references (the server's second, `--references 2`): most pixels keep the first walk's
  // result (both miss, both hit the same surface, the second cannot see), which is then only
  // the write-back's normal form, as combine_pixel would store it.
  const Extraction& second = *more[0];
  const size_t n = first->cls.size();
  std::vector<WalkResult> walks(2);
  for (size_t i = 0; i < n; ++i) {
    if (!first_stands(*first, second, i, tolerance)) {
      combine_pixel(more, tolerance, i, &walks, first);
      continue;
    }
    if (first->has_estimate[i] == 0)
      first->depth[i] = std::numeric_limits<double>::infinity();
    else
      first->has_estimate[i] = 1;
  }
  rebuild_possible_hits(first);
}

void extract_multi(std::span<const Reference* const> refs, const WalkParams& params,
                   const Camera& camera, const RowRunner& rows, Extraction* out) {
  IBRAC_CHECK(!refs.empty());
  extract_one(*refs[0], params, camera, rows, out);
  if (refs.size() == 1) return;
  std::vector<Extraction> more(refs.size() - 1);
  std::vector<const Extraction*> more_of(refs.size() - 1);
  for (size_t k = 1; k < refs.size(); ++k) {
    extract_one(*refs[k], params, camera, rows, &more[k - 1]);
    more_of[k - 1] = &more[k - 1];
  }
  combine_extractions(more_of, params.tolerance, out);
}

}  // namespace ibrac
