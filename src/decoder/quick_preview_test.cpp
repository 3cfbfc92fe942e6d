// The quick preview (quick_preview.h): the reduced reference block by block, R_I at the
// reference's own view giving back the reduced reference, a moved view close to the full-size
// preview, and the nearest of the held references chosen by the server's measure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "decoder/decoder.h"
#include "decoder/quick_preview.h"
#include "decoder/synthetic_reference_test_util.h"

namespace ibrac {
namespace {

constexpr int kSize = 96;
constexpr int kDepthBits = 12;
const Rgb8 kBackground{10, 10, 10};

WalkParams params() {
  return {Aabb{{-1.5, -1.5, -1.0}, {1.5, 1.5, 1.0}}, 0.05, kBackground, kDepthBits};
}

Camera camera_at(double x) {
  return look_at({x, 0, 4}, {0, 0, 0}, {0, 1, 0}, kSize, kSize, kSize);
}

// A near square (z = 0.5, |x|, |y| <= 0.5) over a far plane (z = -0.5, |x|, |y| <= 1.2), both
// coloured by position, so that a misplaced pixel shows as a colour error.
Reference make_reference(const Camera& cam) {
  return testing::synthetic_reference(
      cam, params(), [&](int x, int y) -> std::optional<testing::SurfaceSample> {
        const Vec3 d = cam.pixel_ray(x, y);
        double best = INFINITY;
        Vec3 at;
        for (const auto& [z, half] : {std::pair{0.5, 0.5}, std::pair{-0.5, 1.2}}) {
          const double t = (z - cam.position.z) / d.z;
          const Vec3 q = cam.position + d * t;
          if (t > 0 && t < best && std::fabs(q.x) <= half && std::fabs(q.y) <= half)
            best = t, at = q;
        }
        if (std::isinf(best)) return std::nullopt;
        return testing::SurfaceSample{
            best,
            {static_cast<uint8_t>(128 + 100 * at.x), static_cast<uint8_t>(128 + 100 * at.y),
             static_cast<uint8_t>(at.z > 0 ? 220 : 40)}};
      });
}

TEST(QuickPreview, ReducedReferenceTakesTheNearestCodeAndTheMeanColour) {
  Reference ref;
  ref.camera = look_at({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 3, 3, 3);
  ref.color = ColorImage(3, 3, kBackground);
  ref.depth_code = {0, 7, 5, 9, 2, 0, 0, 0, 4};
  ref.color.at(0, 0) = {100, 0, 1};
  ref.color.at(1, 0) = {101, 3, 2};
  ref.color.at(0, 1) = {103, 4, 2};
  ref.color.at(1, 1) = {102, 6, 2};
  Reference reduced;
  reduce_reference(ref, 2, params(), &reduced);
  ASSERT_EQ(reduced.color.width, 2);
  ASSERT_EQ(reduced.color.height, 2);
  EXPECT_EQ(reduced.camera.focal, 1.5);
  EXPECT_EQ(reduced.depth_code, (std::vector<uint16_t>{9, 5, 0, 4}));
  EXPECT_EQ(reduced.color.at(0, 0), (Rgb8{102, 3, 2}));  // (406 + 2) / 4, (13 + 2) / 4, 7 / 4
  EXPECT_EQ(reduced.color.at(1, 1), kBackground);        // one pixel: itself
  EXPECT_EQ(reduced.inv_depth.size(), 4u);
  EXPECT_EQ(reduced.max_inv.size(), static_cast<size_t>(kMaxInvLevels));
}

TEST(QuickPreview, AtTheReferencesViewItIsTheReducedReference) {
  const Reference ref = make_reference(camera_at(0));
  for (int scale : {2, 4}) {
    Reference reduced;
    reduce_reference(ref, scale, params(), &reduced);
    ColorImage out;
    ASSERT_TRUE(quick_preview(reduced, scale, params(), camera_at(0), &out).ok());
    ASSERT_EQ(out.width, kSize / scale);
    EXPECT_EQ(out.pixels, reduced.color.pixels) << "scale " << scale;
  }
}

// PSNR of the quick preview for `quick_cam`, scaled up by pixel replication, against the
// full-size preview for `cam`.
double psnr_against_full(const Reference& ref, const Camera& cam, int scale,
                         const Camera& quick_cam) {
  ColorImage full, quick;
  EXPECT_TRUE(preview_from_reference(ref, params(), cam, 1, &full).ok());
  Reference reduced;
  reduce_reference(ref, scale, params(), &reduced);
  EXPECT_TRUE(quick_preview(reduced, scale, params(), quick_cam, &quick).ok());
  double se = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const Rgb8 a = full.at(x, y), b = quick.at(x / scale, y / scale);
      se += (a.r - b.r) * (a.r - b.r) + (a.g - b.g) * (a.g - b.g) + (a.b - b.b) * (a.b - b.b);
    }
  const double mse = se / (3.0 * kSize * kSize);
  return 10 * std::log10(255.0 * 255.0 / mse);
}

TEST(QuickPreview, AMovedViewIsCloseToTheFullSizePreview) {
  const Reference ref = make_reference(camera_at(0));
  const Camera moved = camera_at(0.25);
  const double s2 = psnr_against_full(ref, moved, 2, moved);
  const double s4 = psnr_against_full(ref, moved, 4, moved);
  EXPECT_GT(s2, 22.0);
  EXPECT_GT(s4, 18.0);
  // A quick preview of a slightly different view (as a wrong focal or principal point would
  // give) is far from the full one.
  Camera shifted = moved;
  shifted.position = shifted.position + shifted.right * 0.12;
  EXPECT_LT(psnr_against_full(ref, moved, 2, shifted), s2 - 3);
  Camera wider = moved;
  wider.focal *= 1.05;
  EXPECT_LT(psnr_against_full(ref, moved, 2, wider), s2 - 3);
  std::printf("quick preview against the full one: %.2f dB (scale 2), %.2f dB (scale 4)\n", s2, s4);
}

TEST(QuickPreview, NearestCameraByTheServersMeasure) {
  const Vec3 center{0, 0, 0};
  const Camera a = camera_at(-1), b = camera_at(0.5), c = camera_at(2);
  const std::vector<const Camera*> held = {&a, nullptr, &b, &c};
  EXPECT_EQ(nearest_camera(held, camera_at(0.4), center), 2);
  EXPECT_EQ(nearest_camera(held, camera_at(-3), center), 0);
  EXPECT_EQ(nearest_camera(held, camera_at(1.6), center), 3);
  const std::vector<const Camera*> same = {&b, &b};
  EXPECT_EQ(nearest_camera(same, camera_at(0.4), center), 0);
  const std::vector<const Camera*> none = {nullptr};
  EXPECT_EQ(nearest_camera(none, camera_at(0), center), -1);
  EXPECT_NEAR(view_change_degrees(a, a, center), 0.0, 1e-12);
  // A zoom by e is one radian of change.
  Camera zoomed = a;
  zoomed.position = a.position * std::exp(1.0);
  EXPECT_NEAR(view_change_degrees(a, zoomed, center), 180 / 3.14159265358979323846, 1e-9);
}

}  // namespace
}  // namespace ibrac
