// The list of possible hits an Extraction carries (scan order, section 6.5 of docs/bitstream.md)
// and the rules that turn definite hits into possible hits after the walk (6.8, 6.9).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "decoder/epipolar_walk.h"

namespace ibrac {

// Rebuilds ex->possible_hits from ex->cls: every possible hit's index, in scan order.
// Eight classes at a time first: kPossibleHit (2) has bit 1 set, so a word of eight classes
// without any bit 1 holds none (most words: a P-frame has 1-10% possible hits) and is passed
// with one test; a word with one is scanned class by class, as before.
inline void rebuild_possible_hits(Extraction* ex) {
  static_assert(static_cast<uint8_t>(PixelClass::kPossibleHit) == 2);
  ex->possible_hits.clear();
  const PixelClass* cls = ex->cls.data();
  const size_t n = ex->cls.size();
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t word;
    std::memcpy(&word, cls + i, sizeof word);
    if ((word & 0x0202020202020202ull) == 0) continue;
    for (size_t j = i; j < i + 8; ++j)
      if (cls[j] == PixelClass::kPossibleHit) ex->possible_hits.push_back(static_cast<uint32_t>(j));
  }
  for (; i < n; ++i)
    if (cls[i] == PixelClass::kPossibleHit) ex->possible_hits.push_back(static_cast<uint32_t>(i));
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
