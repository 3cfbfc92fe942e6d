// Section 6.7 (several references): the combining rule case by case, and R_I over several
// references against the plain single-reference walk on a synthetic scene whose references are
// made here by intersecting rays with planes (no renderer): the same reference twice classifies
// exactly as once, and two references on either side of a step in depth cover each other's
// disocclusions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "decoder/multi_reference.h"
#include "decoder/synthetic_reference_test_util.h"

namespace ibrac {
namespace {

constexpr int kSize = 64;
constexpr double kFocal = 64;
constexpr int kDepthBits = 12;
constexpr double kTolerance = 0.05;
const Rgb8 kBackground{10, 10, 10};

WalkParams params() {
  return {Aabb{{-1.5, -1.5, -1.0}, {1.5, 1.5, 1.0}}, kTolerance, kBackground, kDepthBits};
}

// A near square z = 0.6 over |x|, |y| <= 0.4 in front of a far plane z = -0.6 over |x|, |y| <=
// 1.2: moving sideways uncovers far-plane pixels behind the square's edges.
struct Hit {
  double t = INFINITY;
  Vec3 p;
};
Hit intersect(const Vec3& o, const Vec3& d) {
  Hit best;
  for (const auto& [z, half] : {std::pair{0.6, 0.4}, std::pair{-0.6, 1.2}}) {
    if (d.z == 0) continue;
    const double t = (z - o.z) / d.z;
    const Vec3 p = o + d * t;
    if (t > 0 && t < best.t && std::fabs(p.x) <= half && std::fabs(p.y) <= half) best = {t, p};
  }
  return best;
}

Camera camera_at(double x) {
  return look_at({x, 0, 4}, {0, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
}

Reference make_reference(const Camera& cam, uint32_t number) {
  Reference ref = testing::synthetic_reference(
      cam, params(), [&](int x, int y) -> std::optional<testing::SurfaceSample> {
        const Hit h = intersect(cam.position, cam.pixel_ray(x, y));
        if (std::isinf(h.t)) return std::nullopt;
        return testing::SurfaceSample{
            h.t,
            {static_cast<uint8_t>(128 + 100 * h.p.x), static_cast<uint8_t>(128 + 100 * h.p.y),
             static_cast<uint8_t>(h.p.z > 0 ? 200 : 60)}};
      });
  ref.frame_number = number;
  return ref;
}

WalkResult hit(double depth, Rgb8 color) {
  WalkResult w;
  w.cls = PixelClass::kDefiniteHit;
  w.has_estimate = true;
  w.depth = depth;
  w.color = color;
  return w;
}
WalkResult miss() {
  WalkResult w;
  w.color = kBackground;
  return w;
}
WalkResult possible(PossibleReason why, bool estimate = false, double depth = 0, Rgb8 c = {}) {
  WalkResult w;
  w.cls = PixelClass::kPossibleHit;
  w.reason = why;
  w.has_estimate = estimate;
  w.depth = estimate ? depth : INFINITY;
  w.color = estimate ? c : kBackground;
  return w;
}

WalkResult combine(std::vector<WalkResult> w) {
  return combine_walks(w, kTolerance);
}

TEST(CombineWalks, OneMissDecidesUnlessAHitContradictsIt) {
  EXPECT_EQ(combine({miss(), miss()}).cls, PixelClass::kDefiniteMiss);
  // A possible hit proves nothing, whatever its reason: the miss stands, as it would alone.
  for (PossibleReason why : {PossibleReason::kLeftReference, PossibleReason::kUnseenStart,
                             PossibleReason::kBehindAtStart, PossibleReason::kTranslucent,
                             PossibleReason::kGrazingExit}) {
    EXPECT_EQ(combine({possible(why), miss()}).cls, PixelClass::kDefiniteMiss);
    EXPECT_EQ(combine({miss(), possible(why)}).cls, PixelClass::kDefiniteMiss);
  }
  EXPECT_EQ(combine({miss(), possible(PossibleReason::kDepthJump, true, 2.0, {1, 1, 1})}).cls,
            PixelClass::kDefiniteMiss);
  // Nothing settled: the first possible hit's reason.
  const WalkResult r =
      combine({possible(PossibleReason::kTranslucent), possible(PossibleReason::kLeftReference)});
  EXPECT_EQ(r.cls, PixelClass::kPossibleHit);
  EXPECT_EQ(r.reason, PossibleReason::kTranslucent);
}

TEST(CombineWalks, OneHitCoversWhatTheOtherCannotSee) {
  const WalkResult r = combine({possible(PossibleReason::kBehindAtStart), hit(3.0, {1, 2, 3})});
  EXPECT_EQ(r.cls, PixelClass::kDefiniteHit);
  EXPECT_EQ(r.color, (Rgb8{1, 2, 3}));
  EXPECT_EQ(r.depth, 3.0);
}

TEST(CombineWalks, AgreeingHitsTakeTheFirstInListOrder) {
  const WalkResult r = combine({hit(3.0, {1, 2, 3}), hit(3.05, {9, 9, 9})});
  EXPECT_EQ(r.cls, PixelClass::kDefiniteHit);
  EXPECT_EQ(r.color, (Rgb8{1, 2, 3}));
  EXPECT_EQ(combine({hit(3.05, {9, 9, 9}), hit(3.0, {1, 2, 3})}).color, (Rgb8{9, 9, 9}));
}

TEST(CombineWalks, ContradictionsAreRendered) {
  // A hit and a miss.
  WalkResult r = combine({miss(), hit(3.0, {1, 2, 3})});
  EXPECT_EQ(r.cls, PixelClass::kPossibleHit);
  EXPECT_EQ(r.reason, PossibleReason::kReferencesDisagree);
  EXPECT_TRUE(r.has_estimate);  // the hit's, for the residual's depth context and previews
  EXPECT_EQ(r.color, (Rgb8{1, 2, 3}));
  // Hits on surfaces far apart in depth (beyond the tolerance in inverse depth).
  r = combine({hit(3.0, {1, 2, 3}), possible(PossibleReason::kDepthJump), hit(4.0, {4, 5, 6})});
  EXPECT_EQ(r.cls, PixelClass::kPossibleHit);
  EXPECT_EQ(r.reason, PossibleReason::kReferencesDisagree);
  EXPECT_EQ(r.color, (Rgb8{1, 2, 3}));
}

TEST(CombineWalks, PossibleHitTakesTheFirstEstimate) {
  const WalkResult r = combine({possible(PossibleReason::kUnseenStart),
                                possible(PossibleReason::kDepthJump, true, 2.5, {7, 8, 9})});
  EXPECT_EQ(r.cls, PixelClass::kPossibleHit);
  EXPECT_EQ(r.reason, PossibleReason::kUnseenStart);
  EXPECT_TRUE(r.has_estimate);
  EXPECT_EQ(r.depth, 2.5);
  EXPECT_EQ(r.color, (Rgb8{7, 8, 9}));
}

TEST(CombineWalks, OneWalkIsItself) {
  for (const WalkResult& w : {miss(), hit(2.0, {3, 4, 5}), possible(PossibleReason::kGrazingExit),
                              possible(PossibleReason::kDepthJump, true, 2.0, {5, 6, 7})}) {
    const WalkResult r = combine({w});
    EXPECT_EQ(r.cls, w.cls);
    EXPECT_EQ(r.reason, w.reason);
    EXPECT_EQ(r.has_estimate, w.has_estimate);
    EXPECT_EQ(r.color, w.color);
  }
}

void expect_same(const Extraction& a, const Extraction& b) {
  ASSERT_EQ(a.cls.size(), b.cls.size());
  for (size_t i = 0; i < a.cls.size(); ++i) {
    ASSERT_EQ(a.cls[i], b.cls[i]) << i;
    ASSERT_EQ(a.reason[i], b.reason[i]) << i;
    ASSERT_EQ(a.has_estimate[i], b.has_estimate[i]) << i;
    ASSERT_EQ(a.color.pixels[i], b.color.pixels[i]) << i;
    if (a.has_estimate[i]) {
      ASSERT_EQ(a.depth[i], b.depth[i]) << i;
    }
  }
  EXPECT_EQ(a.possible_hits, b.possible_hits);
}

TEST(ExtractMulti, TheSameReferenceTwiceIsOneReference) {
  const Reference ref = make_reference(camera_at(-0.5), 0);
  for (double x : {-0.5, 0.0, 0.3}) {
    Extraction one, two, three;
    extract(ref, params(), camera_at(x), 1, &one);
    const Reference* twice[2] = {&ref, &ref};
    extract_multi(twice, params(), camera_at(x), 2, &two);
    expect_same(one, two);
    const Reference* once[1] = {&ref};
    extract_multi(once, params(), camera_at(x), 1, &three);
    expect_same(one, three);
  }
}

TEST(ExtractMulti, ReferencesOnEitherSideCoverEachOthersDisocclusions) {
  const Reference left = make_reference(camera_at(-0.6), 0);
  const Reference right = make_reference(camera_at(0.6), 8);
  const Camera mid = camera_at(0.1);
  Extraction from_left, from_right, both;
  extract(left, params(), mid, 1, &from_left);
  extract(right, params(), mid, 1, &from_right);
  const Reference* refs[2] = {&left, &right};
  extract_multi(refs, params(), mid, 1, &both);
  // The uncovered far plane beside the square and the parts one reference does not see:
  // possible hits from either alone, fewer with both, all of them outlines where the two
  // references' proofs disagree (each sees the strip the other cannot).
  ASSERT_GT(from_left.possible_hits.size(), 100u);
  ASSERT_GT(from_right.possible_hits.size(), 100u);
  EXPECT_LT(both.possible_hits.size() * 3, from_left.possible_hits.size() * 2);
  EXPECT_LT(both.possible_hits.size() * 3, from_right.possible_hits.size() * 2);
  for (uint32_t i : both.possible_hits)
    ASSERT_EQ(both.reason[i], PossibleReason::kReferencesDisagree) << i;
  // No pixel gets a class that no reference gives it, except a rendered one; a hit comes from
  // the first reference that has one, in list order.
  for (size_t i = 0; i < both.cls.size(); ++i) {
    const PixelClass c = both.cls[i];
    if (c == PixelClass::kPossibleHit) continue;
    ASSERT_TRUE(c == from_left.cls[i] || c == from_right.cls[i]) << i;
    if (c == PixelClass::kDefiniteMiss) {
      ASSERT_NE(from_left.cls[i], PixelClass::kDefiniteHit) << i;
      ASSERT_NE(from_right.cls[i], PixelClass::kDefiniteHit) << i;
    } else {
      const Extraction& first =
          from_left.cls[i] == PixelClass::kDefiniteHit ? from_left : from_right;
      ASSERT_EQ(both.color.pixels[i], first.color.pixels[i]) << i;
    }
  }
  // Hits lie on the true surface (outline pixels, areas in the references, may go either way).
  size_t hits = 0, wrong = 0;
  for (size_t i = 0; i < both.cls.size(); ++i) {
    if (both.cls[i] != PixelClass::kDefiniteHit) continue;
    const int x = static_cast<int>(i % kSize), y = static_cast<int>(i / kSize);
    const Hit h = intersect(mid.position, mid.pixel_ray(x, y));
    ++hits;
    if (std::isinf(h.t) || std::fabs(both.depth[i] - h.t) > 0.02 * h.t) ++wrong;
  }
  EXPECT_GT(hits, static_cast<size_t>(kSize * kSize / 5));
  EXPECT_LT(wrong * 20, hits);
}

// combine_extractions' two-reference path (the first walk kept where it stands) against the plain
// loop of combine_walks, bit for bit: every pair of classes, depths that agree, nearly agree and
// differ, estimates or none, and a first walk whose depth without an estimate is not yet +inf
// (the write-back's normal form).
Extraction random_extraction(std::mt19937* rng, size_t n) {
  Extraction ex;
  ex.width = static_cast<int>(n);
  ex.height = 1;
  ex.color.width = ex.width;
  ex.color.height = 1;
  const double depths[] = {3.0, 3.0, 3.1, 3.15, 3.16, 6.0, INFINITY, 0.0};
  for (size_t i = 0; i < n; ++i) {
    const auto cls = static_cast<PixelClass>((*rng)() % 3);
    ex.cls.push_back(cls);
    ex.reason.push_back(cls == PixelClass::kPossibleHit
                            ? static_cast<PossibleReason>(1 + (*rng)() % 9)
                            : PossibleReason::kNone);
    const bool estimate = cls == PixelClass::kDefiniteHit || (*rng)() % 2;
    ex.has_estimate.push_back(estimate ? static_cast<uint8_t>(1 + (*rng)() % 2) : 0);
    ex.depth.push_back(estimate || (*rng)() % 2 ? depths[(*rng)() % 8] : INFINITY);
    ex.color.pixels.push_back({static_cast<uint8_t>((*rng)()), static_cast<uint8_t>((*rng)()), 7});
  }
  return ex;
}

TEST(CombineExtractions, TwoReferencesEqualThePlainLoopBitForBit) {
  std::mt19937 rng(10);
  for (int round = 0; round < 20; ++round) {
    Extraction first = random_extraction(&rng, 512);
    const Extraction second = random_extraction(&rng, 512);
    Extraction plain = first;
    const Extraction* more[] = {&second};
    combine_extractions(more, kTolerance, &first);
    combine_extractions_plain(more, kTolerance, &plain);
    EXPECT_EQ(first.cls, plain.cls);
    EXPECT_EQ(first.reason, plain.reason);
    EXPECT_EQ(first.color.pixels, plain.color.pixels);
    EXPECT_EQ(first.has_estimate, plain.has_estimate);
    ASSERT_EQ(first.depth.size(), plain.depth.size());
    EXPECT_EQ(std::memcmp(first.depth.data(), plain.depth.data(), first.depth.size() * 8), 0);
    EXPECT_EQ(first.possible_hits, plain.possible_hits);
  }
}

}  // namespace
}  // namespace ibrac
