// The list of possible hits an Extraction carries (scan order, section 6.5 of docs/bitstream.md)
// and the rules that turn definite hits into possible hits after the walk (6.8, 6.9).
#pragma once

#include <cstddef>
#include <cstdint>

#include "decoder/epipolar_walk.h"

namespace ibrac {

// Rebuilds ex->possible_hits from ex->cls: every possible hit's index, in scan order.
inline void rebuild_possible_hits(Extraction* ex) {
  ex->possible_hits.clear();
  for (size_t i = 0; i < ex->cls.size(); ++i)
    if (ex->cls[i] == PixelClass::kPossibleHit)
      ex->possible_hits.push_back(static_cast<uint32_t>(i));
}

// Turns every definite hit (x, y) for which demote(x, y, index) holds into a possible hit with
// `reason`, in scan order, and rebuilds the list if any changed.
template <typename Predicate>
void demote_definite_hits(Extraction* ex, PossibleReason reason, Predicate demote) {
  bool changed = false;
  for (int y = 0; y < ex->height; ++y)
    for (int x = 0; x < ex->width; ++x) {
      const size_t i = static_cast<size_t>(y) * ex->width + x;
      if (ex->cls[i] != PixelClass::kDefiniteHit || !demote(x, y, i)) continue;
      ex->cls[i] = PixelClass::kPossibleHit;
      ex->reason[i] = reason;
      changed = true;
    }
  if (changed) rebuild_possible_hits(ex);
}

}  // namespace ibrac
