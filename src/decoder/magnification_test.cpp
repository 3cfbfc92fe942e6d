// Section 6.9 (sharp zooms): the magnification measure against the footprint ratio worked out
// by hand, and the rule over R_I's extraction of a synthetic plane (made here by intersecting
// rays with it, no renderer) seen from a camera that came closer than the reference's.
#include "decoder/magnification.h"

#include <gtest/gtest.h>

#include <cmath>

#include "decoder/bitstream.h"
#include "decoder/crc32.h"
#include "decoder/multi_reference.h"
#include "decoder/predicted_frame.h"
#include "decoder/synthetic_reference_test_util.h"

namespace ibrac {
namespace {

constexpr int kSize = 48;
constexpr double kFocal = 48;
constexpr int kDepthBits = 12;
const Rgb8 kBackground{0, 0, 0};

WalkParams params(int magnification) {
  return {Aabb{{-2, -2, -1}, {2, 2, 1}}, 0.05, kBackground, kDepthBits, magnification};
}

// The plane z = 0 over |x|, |y| <= 1.5, seen from (0, 0, distance) looking at the origin.
Camera camera_at(double distance, double focal = kFocal) {
  return look_at({0, 0, distance}, {0, 0, 0}, {0, 1, 0}, focal, kSize, kSize);
}

Reference plane_reference(const Camera& cam) {
  return testing::synthetic_reference(
      cam, params(0), [&](int x, int y) -> std::optional<testing::SurfaceSample> {
        const Vec3 d = cam.pixel_ray(x, y);
        const double t = -cam.position.z / d.z;
        const Vec3 p = cam.position + d * t;
        if (std::fabs(p.x) > 1.5 || std::fabs(p.y) > 1.5) return std::nullopt;
        return testing::SurfaceSample{t, {static_cast<uint8_t>(100 + 50 * p.x), 90, 40}};
      });
}

TEST(Magnification, LimitCodeRoundsToSixtyFourthsAndStaysInRange) {
  EXPECT_EQ(magnification_limit_code(0), 0);
  EXPECT_EQ(magnification_limit_code(1.0), 64);
  EXPECT_EQ(magnification_limit_code(1.25), 80);
  EXPECT_EQ(magnification_limit_code(1.26), 81);  // 80.64 rounds up
  EXPECT_EQ(magnification_limit_code(255.0 / 64.0), 255);
  EXPECT_EQ(magnification_limit_code(9.0), 255);
}

// At the center pixel of a frontal plane the ratio is focal_N * z_R / (focal_R * t_N): 4 / 2.5
// = 1.6 for a camera at distance 2.5 against a reference at 4, the same focal length.
TEST(Magnification, CenterPixelRatioIsTheDepthRatio) {
  const Reference ref = plane_reference(camera_at(4));
  const Camera near = camera_at(2.5);
  const int c = kSize / 2;
  const double t = 2.5;                                     // the plane's view depth at every pixel
  EXPECT_TRUE(magnified_beyond(ref, near, c, c, t, 102));   // 102 / 64 = 1.594 < 1.6
  EXPECT_FALSE(magnified_beyond(ref, near, c, c, t, 103));  // 1.609 > 1.6
  EXPECT_FALSE(magnified_beyond(ref, near, c, c, t, 0));    // off
  // A longer focal length magnifies as coming closer does: 1.5 x at the reference's distance.
  const Camera tele = camera_at(4, 1.5 * kFocal);
  EXPECT_TRUE(magnified_beyond(ref, tele, c, c, 4.0, 95));   // 1.484 < 1.5
  EXPECT_FALSE(magnified_beyond(ref, tele, c, c, 4.0, 97));  // 1.516 > 1.5
  // Moving away minifies: never beyond a limit of at least 1.
  EXPECT_FALSE(magnified_beyond(ref, camera_at(5), c, c, 5.0, 64));
}

// Over the whole frame: with the limit above the zoom's magnification nothing changes; below it
// every definite hit becomes a possible hit that keeps its estimate, the misses stay misses, and
// possible_hits lists them in scan order. The reference's own view is never touched (6.0).
TEST(Magnification, RuleTurnsMagnifiedHitsIntoPossibleHits) {
  const Reference ref = plane_reference(camera_at(4));
  const Camera near = camera_at(3.2);  // 1.25 x
  const RowRunner rows(1);
  Extraction plain;
  extract(ref, params(0), near, rows, &plain);
  size_t hits = 0;
  for (PixelClass c : plain.cls) hits += c == PixelClass::kDefiniteHit;
  ASSERT_GT(hits, plain.cls.size() / 2);

  const Reference* refs[1] = {&ref};
  Extraction loose, strict;
  extract_multi(refs, params(magnification_limit_code(1.5)), near, rows, &loose);
  EXPECT_EQ(loose.cls, plain.cls);
  EXPECT_EQ(loose.possible_hits, plain.possible_hits);

  extract_multi(refs, params(magnification_limit_code(1.125)), near, rows, &strict);
  std::vector<uint32_t> expected;
  for (size_t i = 0; i < plain.cls.size(); ++i) {
    if (plain.cls[i] == PixelClass::kDefiniteHit) {
      EXPECT_EQ(strict.cls[i], PixelClass::kPossibleHit) << i;
      EXPECT_EQ(strict.reason[i], PossibleReason::kMagnified) << i;
      EXPECT_TRUE(strict.has_estimate[i]) << i;
      EXPECT_EQ(strict.depth[i], plain.depth[i]) << i;
    } else {
      EXPECT_EQ(strict.cls[i], plain.cls[i]) << i;
    }
    if (strict.cls[i] == PixelClass::kPossibleHit) expected.push_back(static_cast<uint32_t>(i));
  }
  EXPECT_EQ(strict.possible_hits, expected);

  Extraction own;
  extract_multi(refs, params(64), ref.camera, rows, &own);
  for (PixelClass c : own.cls) EXPECT_NE(c, PixelClass::kPossibleHit);
}

// With two references, one magnified and one not, the other's definite hit decides (6.7): the
// rule costs rendered pixels only where no reference sees the surface at its own scale.
TEST(Magnification, AnUnmagnifiedReferenceStillDecides) {
  const Reference far = plane_reference(camera_at(4));
  const Reference close = plane_reference(camera_at(3.0));
  const Camera view = camera_at(3.1);  // far: 1.29 x; close: 0.97 x
  const RowRunner rows(1);
  const Reference* both[2] = {&far, &close};
  const Reference* far_only[1] = {&far};
  Extraction ex_both, ex_far;
  const WalkParams p = params(magnification_limit_code(1.125));
  extract_multi(both, p, view, rows, &ex_both);
  extract_multi(far_only, p, view, rows, &ex_far);
  size_t magnified_far = 0, magnified_both = 0;
  for (size_t i = 0; i < ex_far.cls.size(); ++i) {
    magnified_far += ex_far.reason[i] == PossibleReason::kMagnified;
    magnified_both += ex_both.reason[i] == PossibleReason::kMagnified;
  }
  EXPECT_GT(magnified_far, 100u);
  EXPECT_EQ(magnified_both, 0u);
  EXPECT_LT(ex_both.possible_hits.size(), ex_far.possible_hits.size() / 4);
}

// Header byte 75 (section 2): written and read back; 1..63 (a limit below 1) is corrupt, named
// with its offset; in version 1 the byte is reserved.
TEST(Magnification, HeaderByteIsCheckedAndReservedInVersion1) {
  SequenceHeader h;
  h.width = 8;
  h.height = 8;
  h.bounds = Aabb{{0, 0, 0}, {1, 1, 1}};
  h.tolerance = 0.05;
  h.depth_bits = 12;
  h.magnification = 80;
  std::vector<uint8_t> b = write_sequence_header(h);
  EXPECT_EQ(b[75], 80);
  SequenceHeader got;
  ASSERT_TRUE(parse_sequence_header(b, &got).ok());
  EXPECT_EQ(got.magnification, 80);
  EXPECT_EQ(walk_params_of(got).magnification, 80);
  auto reparse = [&](uint8_t version, uint8_t value) {
    b[4] = version;
    b[75] = value;
    const uint32_t c = crc32(b.data(), 76);
    for (int i = 0; i < 4; ++i) b[76 + i] = static_cast<uint8_t>(c >> (8 * i));
    return parse_sequence_header(b, &got);
  };
  Status s = reparse(2, 63);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt) << s.message();
  EXPECT_NE(s.message().find("magnification 63 at byte 75"), std::string::npos) << s.message();
  EXPECT_TRUE(reparse(2, 255).ok());
  EXPECT_TRUE(reparse(2, 0).ok());
  EXPECT_EQ(got.magnification, 0);
  s = reparse(1, 64);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt) << s.message();
  EXPECT_NE(s.message().find("reserved"), std::string::npos) << s.message();
  EXPECT_TRUE(reparse(1, 0).ok());
}

}  // namespace
}  // namespace ibrac
