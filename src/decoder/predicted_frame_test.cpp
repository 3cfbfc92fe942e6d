// The decoder's passes between R_I and the residual against their plain twins, bit for bit:
// finish_predicted_frame (rows split over threads, a word of classes at a time) against
// finish_predicted_frame_plain, and the possible-hit list gathered band by band inside the rows
// (PossibleHitBands, as extract() does) against rebuild_possible_hits' one pass.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "decoder/epipolar_walk.h"
#include "decoder/possible_hits.h"
#include "decoder/predicted_frame.h"
#include "decoder/reference.h"
#include "decoder/row_pool.h"
#include "decoder/synthetic_reference_test_util.h"

namespace ibrac {
namespace {

const Rgb8 kBackground{10, 20, 30};
const Aabb kBounds{{-1, -1, -1}, {1, 1, 1}};

Reference random_reference(int w, int h, uint32_t seed) {
  return testing::random_depth_reference(w, h, seed, kBackground);
}

// The runners a decoder may be given: plain threads, and a pool's tasks.
struct Runners {
  RowPool pool{3};
  std::vector<std::pair<std::string, RowRunner>> all() {
    return {{"1 thread", RowRunner(1)},
            {"2 threads", RowRunner(2)},
            {"5 threads", RowRunner(5)},
            {"a pool of 3", RowRunner(pool.runner())}};
  }
};

TEST(KnownOfClasses, EveryByteValueAndEveryAlignmentGiveThePlainTest) {
  std::vector<PixelClass> cls(256 + 19);
  for (size_t i = 0; i < cls.size(); ++i) cls[i] = static_cast<PixelClass>((i * 7 + 3) % 256);
  cls[40] = cls[41] = PixelClass::kPossibleHit;
  for (size_t begin : {0, 1, 5, 8}) {
    for (size_t end : {cls.size(), cls.size() - 3, begin + 7, begin + 9}) {
      std::vector<uint8_t> got(cls.size(), 77), want(cls.size(), 77);
      known_of_classes(cls.data(), begin, end, got.data());
      for (size_t i = begin; i < end; ++i) want[i] = cls[i] != PixelClass::kPossibleHit;
      EXPECT_EQ(got, want) << "[" << begin << ", " << end << ")";
    }
  }
}

void expect_same_finish(const PredictedFrame& got, const PredictedFrame& want,
                        const std::string& what) {
  EXPECT_EQ(got.known, want.known) << what;
  EXPECT_EQ(got.with_depth, want.with_depth) << what;
  EXPECT_EQ(std::memcmp(&got.mapping, &want.mapping, sizeof got.mapping), 0) << what;
  ASSERT_EQ(got.depth_code.size(), want.depth_code.size()) << what;
  ASSERT_EQ(got.estimate_code.size(), want.estimate_code.size()) << what;
  // The neighbour bits are specified at possible hits only.
  ASSERT_EQ(got.known_neighbours.size(), want.known_neighbours.size()) << what;
  for (const uint32_t i : want.extraction.possible_hits)
    ASSERT_EQ(got.known_neighbours[i], want.known_neighbours[i]) << what << ", pixel " << i;
  // Without depth the codes are unspecified (nothing reads them); with depth, the plain ones.
  if (!want.with_depth) return;
  EXPECT_EQ(got.depth_code, want.depth_code) << what;
  EXPECT_EQ(got.estimate_code, want.estimate_code) << what;
}

TEST(FinishPredictedFrame, EveryRunnerGivesThePlainDefinitionsArrays) {
  Runners runners;
  const int sizes[][2] = {{1, 1}, {13, 9}, {93, 40}, {130, 67}};
  for (const auto& s : sizes) {
    const Reference ref = random_reference(s[0], s[1], s[0] * 31 + s[1]);
    const WalkParams params{kBounds, 0.05, kBackground, 12, 0};
    const Camera moved = look_at({0.6, 0.1, 3.9}, {0, 0, 0}, {0, 1, 0}, s[0], s[0], s[1]);
    PredictedFrame base;
    extract(ref, params, moved, 1, &base.extraction);
    size_t possible = 0, estimates = 0;
    for (size_t i = 0; i < base.extraction.cls.size(); ++i) {
      possible += base.extraction.cls[i] == PixelClass::kPossibleHit;
      estimates += base.extraction.has_estimate[i];
    }
    if (s[0] > 50) {  // the test must see every case it guards
      EXPECT_GT(possible, 0u);
      EXPECT_GT(estimates, possible);
    }
    for (const bool with_depth : {false, true}) {
      PredictedFrame want = base;
      finish_predicted_frame_plain(params, moved, with_depth, &want);
      for (auto& [name, rows] : runners.all()) {
        const std::string what = std::to_string(s[0]) + "x" + std::to_string(s[1]) + ", " + name +
                                 (with_depth ? ", with depth" : "");
        PredictedFrame fresh = base;
        finish_predicted_frame(params, moved, with_depth, rows, &fresh);
        expect_same_finish(fresh, want, what);
        // Storage another frame left, larger and full of other values, as a decoder reuses it.
        PredictedFrame reused;
        reused.known.assign(70000, 9);
        reused.depth_code.assign(70000, 7);
        reused.estimate_code.assign(70000, 7);
        reused.known_neighbours.assign(70000, 0xff);
        reused.extraction = base.extraction;
        finish_predicted_frame(params, moved, with_depth, rows, &reused);
        expect_same_finish(reused, want, what + ", reused storage");
      }
    }
  }
}

TEST(PossibleHitBands, EveryRunnersBandsJoinToTheOnePassList) {
  Runners runners;
  std::mt19937 rng(5);
  const int sizes[][2] = {{1, 1}, {7, 3}, {64, 8}, {37, 29}, {100, 81}};
  for (const auto& s : sizes) {
    const int w = s[0], h = s[1];
    Extraction ex;
    ex.width = w;
    ex.height = h;
    ex.cls.resize(static_cast<size_t>(w) * h);
    for (PixelClass& c : ex.cls) c = static_cast<PixelClass>(rng() % 3 == 0 ? 2 : rng() % 2);
    rebuild_possible_hits(&ex);
    const std::vector<uint32_t> want = ex.possible_hits;
    for (auto& [name, rows] : runners.all()) {
      PossibleHitBands hits(h);
      parallel_rows(h, rows, [&](int y0, int y1) { hits.collect(ex.cls.data(), w, y0, y1); });
      std::vector<uint32_t> got{1, 2, 3};  // gather replaces what the list held
      hits.gather(&got);
      EXPECT_EQ(got, want) << w << "x" << h << ", " << name;
    }
  }
}

TEST(PossibleHitBands, ExtractsListIsTheOnePassListOfItsClasses) {
  Runners runners;
  const Reference ref = random_reference(93, 40, 3);
  const WalkParams params{kBounds, 0.05, kBackground, 12, 0};
  const Camera moved = look_at({0.6, 0.1, 3.9}, {0, 0, 0}, {0, 1, 0}, 93, 93, 40);
  for (auto& [name, rows] : runners.all()) {
    for (const Traversal t : {Traversal::kHierarchical, Traversal::kPlain}) {
      Extraction ex;
      extract(ref, params, moved, rows, &ex, t);
      Extraction rebuilt = ex;
      rebuild_possible_hits(&rebuilt);
      EXPECT_FALSE(ex.possible_hits.empty()) << name;
      EXPECT_EQ(ex.possible_hits, rebuilt.possible_hits) << name;
    }
  }
}

}  // namespace
}  // namespace ibrac
