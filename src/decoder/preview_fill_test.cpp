// fill_preview_holes on hand-made extractions: which pixels are holes, which side fills a run.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "decoder/decoder.h"

namespace ibrac {
namespace {

constexpr double kFar = std::numeric_limits<double>::infinity();
const Rgb8 kNear{200, 0, 0}, kBack{0, 0, 90}, kStreak{1, 2, 3};

struct Px {
  PixelClass cls;
  Rgb8 color;
  double depth;  // +inf without an estimate
  PossibleReason reason = PossibleReason::kNone;
};

Px hit(Rgb8 c, double depth) {
  return {PixelClass::kDefiniteHit, c, depth};
}
Px miss() {
  return {PixelClass::kDefiniteMiss, kBack, kFar};
}
Px hole() {
  return {PixelClass::kPossibleHit, kStreak, kFar, PossibleReason::kLeftReference};
}
Px jump() {
  return {PixelClass::kPossibleHit, kNear, 1.0, PossibleReason::kDepthJump};
}

Extraction make(int w, const std::vector<Px>& px) {
  Extraction ex;
  ex.width = w;
  ex.height = static_cast<int>(px.size()) / w;
  ex.color.width = ex.width;
  ex.color.height = ex.height;
  for (const Px& p : px) {
    ex.cls.push_back(p.cls);
    ex.reason.push_back(p.reason);
    ex.color.pixels.push_back(p.color);
    const bool estimate = p.depth != kFar;
    ex.has_estimate.push_back(estimate ? 1 : 0);
    ex.depth.push_back(p.depth);
  }
  return ex;
}

TEST(PreviewFill, RunBetweenASurfaceAndTheBackgroundTakesTheBackground) {
  // A silhouette's edge, then the region the new view uncovers, then background: the streak
  // the nearer surface's estimate would draw becomes background.
  Extraction ex = make(6, {hit(kNear, 1), hit(kNear, 1), jump(), jump(), hole(), miss()});
  fill_preview_holes(&ex);
  for (int x = 2; x < 5; ++x) EXPECT_EQ(ex.color.pixels[x], kBack) << x;
  EXPECT_EQ(ex.color.pixels[0], kNear);
}

TEST(PreviewFill, TheFartherOfTwoSurfacesFills) {
  const Rgb8 far_color{10, 120, 10};
  Extraction ex = make(5, {hit(far_color, 9), hole(), hole(), hit(kNear, 2), hit(kNear, 2)});
  fill_preview_holes(&ex);
  EXPECT_EQ(ex.color.pixels[1], far_color);
  EXPECT_EQ(ex.color.pixels[2], far_color);
  Extraction mirrored = make(5, {hit(kNear, 2), hole(), hole(), hit(far_color, 9), miss()});
  fill_preview_holes(&mirrored);
  EXPECT_EQ(mirrored.color.pixels[1], far_color);
}

TEST(PreviewFill, EstimatesOtherThanDepthJumpsAndSettledPixelsStay) {
  Px grazing = {PixelClass::kPossibleHit, kNear, 1.0, PossibleReason::kGrazingExit};
  Extraction ex = make(4, {miss(), grazing, hit(kNear, 1), miss()});
  fill_preview_holes(&ex);
  EXPECT_EQ(ex.color.pixels[0], kBack);
  EXPECT_EQ(ex.color.pixels[1], kNear);
  EXPECT_EQ(ex.color.pixels[2], kNear);
}

TEST(PreviewFill, RunsAtTheImageEdgeAndWholeRows) {
  // Row 0: a run at the left edge takes its only neighbour. Row 1: all holes, the row above.
  Extraction ex = make(3, {hole(), hole(), hit(kNear, 1), hole(), hole(), hole()});
  fill_preview_holes(&ex);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(ex.color.pixels[i], kNear) << i;
  // A first row of holes only keeps R_I's colours.
  Extraction top = make(2, {hole(), hole()});
  fill_preview_holes(&top);
  EXPECT_EQ(top.color.pixels[0], kStreak);
}

}  // namespace
}  // namespace ibrac
