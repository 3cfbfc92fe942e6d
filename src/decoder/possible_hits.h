// The list of possible hits an Extraction carries (scan order, section 6.5 of docs/bitstream.md)
// and the rules that turn definite hits into possible hits after the walk (6.8, 6.9).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "decoder/epipolar_walk.h"
#include "decoder/parallel_rows.h"

namespace ibrac {

// fn(i) for every possible hit i among cls[begin, end), in scan order. Eight classes at a time
// first: kPossibleHit (2) has bit 1 set, so a word of eight classes without any bit 1 holds none
// (most words: a P-frame has 1-10% possible hits) and is passed with one test; a word with one
// is scanned class by class.
template <class Fn>
void for_each_possible_hit(const PixelClass* cls, size_t begin, size_t end, Fn&& fn) {
  static_assert(static_cast<uint8_t>(PixelClass::kPossibleHit) == 2);
  size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    uint64_t word;
    std::memcpy(&word, cls + i, sizeof word);
    if ((word & 0x0202020202020202ull) == 0) continue;
    for (size_t j = i; j < i + 8; ++j)
      if (cls[j] == PixelClass::kPossibleHit) fn(j);
  }
  for (; i < end; ++i)
    if (cls[i] == PixelClass::kPossibleHit) fn(i);
}

// Appends to *out the index of every possible hit among cls[begin, end), in scan order.
inline void append_possible_hits(const PixelClass* cls, size_t begin, size_t end,
                                 std::vector<uint32_t>* out) {
  for_each_possible_hit(cls, begin, end,
                        [out](size_t i) { out->push_back(static_cast<uint32_t>(i)); });
}

// Rebuilds ex->possible_hits from ex->cls: every possible hit's index, in scan order (the plain
// twin of PossibleHitBands).
inline void rebuild_possible_hits(Extraction* ex) {
  ex->possible_hits.clear();
  append_possible_hits(ex->cls.data(), 0, ex->cls.size(), &ex->possible_hits);
}

// The same list gathered inside parallel_rows: each call of the rows' function scans the rows it
// has just classified (on its own thread, while they are in its cache) into the list of the band
// it starts at, and gather() joins the bands in row order. A serial pass over every class of the
// frame becomes a copy of its few thousand possible hits. parallel_rows starts every call at a
// multiple of kRowBand, so no two calls share a band's list.
class PossibleHitBands {
 public:
  explicit PossibleHitBands(int height) : bands_(static_cast<size_t>(height / kRowBand + 1)) {}

  // Rows [y0, y1) of a frame `width` pixels wide; y0 is a multiple of kRowBand.
  void collect(const PixelClass* cls, int width, int y0, int y1) {
    append_possible_hits(cls, static_cast<size_t>(y0) * width, static_cast<size_t>(y1) * width,
                         &bands_[static_cast<size_t>(y0 / kRowBand)]);
  }

  void gather(std::vector<uint32_t>* out) const {
    out->clear();
    for (const std::vector<uint32_t>& b : bands_) out->insert(out->end(), b.begin(), b.end());
  }

 private:
  std::vector<std::vector<uint32_t>> bands_;
};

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
