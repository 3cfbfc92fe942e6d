// R_I's classification on scenes whose answer is known (issue 3, "Classification on analytic
// scenes"): the scenes are real meshes rendered by the real mesh renderer; the expected classes
// come from closed-form ray intersections with the same plane and sphere.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "decoder/predicted_frame.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "volume/volume_scene.h"

namespace ibrac {
namespace {

using testing::coarse_settings;
using testing::fast_settings;
using testing::must;
using testing::orbit_camera;

constexpr int kSize = 128;
constexpr double kFocal = 150.0;

struct Prepared {
  Reference ref;
  PredictedFrame frame;
  WalkParams params;
};

Prepared predict(const ModelRenderer& r, const Camera& ref_cam, const Camera& cam, double tol,
                 bool with_depth = false) {
  Prepared p;
  p.params = {stream_bounds(r.bounds()), tol, r.background()};
  p.ref = render_reference(r, ref_cam, p.params, 0);
  prepare_predicted_frame(p.ref, p.params, cam, with_depth, 2, &p.frame);
  return p;
}

std::shared_ptr<const ModelRenderer> plane_scene(double half) {
  MeshScene s;
  append_quad(&s.mesh, {-half, -half, 0}, {2 * half, 0, 0}, {0, 2 * half, 0});
  return must(make_mesh_renderer(std::move(s), fast_settings().mesh));
}

TEST(Classification, StillCameraGivesNoResidualAndTheReferenceItself) {
  auto scene = make_builtin_mesh(fast_settings().mesh);
  const Aabb b = scene->bounds();
  const Camera cam = orbit_camera(b.center(), 2.6 * b.radius(), 20, kSize, kSize, kFocal);
  Prepared p = predict(*scene, cam, cam, kDefaultTolerance);
  EXPECT_EQ(p.frame.extraction.possible_hits.size(), 0u);
  size_t differing = 0;
  for (size_t i = 0; i < p.ref.color.size(); ++i)
    differing += p.frame.extraction.color.pixels[i] != p.ref.color.pixels[i];
  EXPECT_EQ(differing, 0u);
}

TEST(Classification, PlaneFromMovedCameraIsDefiniteHitWhereverTheReferenceSawIt) {
  auto scene = plane_scene(1.0);
  const Vec3 c{0, 0, 0};
  const Camera ref_cam = orbit_camera(c, 3.0, 0, kSize, kSize, kFocal);
  for (const Camera& cam : {orbit_camera(c, 3.0, 7, kSize, kSize, kFocal),
                            orbit_camera(c, 2.4, -4, kSize, kSize, kFocal)}) {
    Prepared p = predict(*scene, ref_cam, cam, kDefaultTolerance);
    const ReferenceProjection proj(ref_cam);
    int checked = 0, wrong = 0;
    for (int y = 0; y < kSize; ++y) {
      for (int x = 0; x < kSize; ++x) {
        const Vec3 d = cam.pixel_ray(x, y);
        if (d.z >= 0) continue;
        const double t = -cam.position.z / d.z;
        const Vec3 X = cam.position + d * t;
        if (std::fabs(X.x) > 1 || std::fabs(X.y) > 1) continue;
        // Seen by the reference, two pixels clear of the plane's outline there?
        const Vec3 q = X - proj.position;
        const double u = dot(q, proj.row_x) / dot(q, proj.row_w);
        const double v = dot(q, proj.row_y) / dot(q, proj.row_w);
        bool interior = true;
        for (int j = -2; j <= 2 && interior; ++j)
          for (int i = -2; i <= 2 && interior; ++i) {
            const int px = static_cast<int>(std::floor(u)) + i,
                      py = static_cast<int>(std::floor(v)) + j;
            interior = px >= 0 && py >= 0 && px < kSize && py < kSize &&
                       p.ref.depth_code[static_cast<size_t>(py) * kSize + px] != 0;
          }
        if (!interior) continue;
        ++checked;
        wrong +=
            p.frame.extraction.cls[static_cast<size_t>(y) * kSize + x] != PixelClass::kDefiniteHit;
      }
    }
    EXPECT_GT(checked, kSize * kSize / 4);
    EXPECT_EQ(wrong, 0);
  }
}

TEST(Classification, EmptyViewGivesDefiniteMisses) {
  // A scene whose only object is behind the camera: every ray that enters the bounds meets
  // nothing, so R_I must call every pixel a definite miss (no residual at all).
  auto scene = plane_scene(1.0);
  const Camera ref_cam = orbit_camera({0, 0, 0}, 3.0, 0, kSize, kSize, kFocal);
  // Looking at the plane's back from the side, at a point well off the plane.
  const Camera cam = look_at({0, 0, 3}, {0, 0, 6}, {0, 1, 0}, kFocal, kSize, kSize);
  Prepared p = predict(*scene, ref_cam, cam, kDefaultTolerance);
  for (size_t i = 0; i < p.frame.extraction.cls.size(); ++i)
    ASSERT_EQ(p.frame.extraction.cls[i], PixelClass::kDefiniteMiss) << "pixel " << i;
}

TEST(Classification, SphereBeforePlaneLeavesPossibleHitsInTheDisoccludedBand) {
  const Vec3 sc{0, 0, 0.9};
  const double sr = 0.45;
  MeshScene s;
  // The whole box stays inside both views, so every possible hit has to come from the sphere.
  append_quad(&s.mesh, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0});
  append_uv_sphere(&s.mesh, sc, sr, 160);
  auto scene = must(make_mesh_renderer(std::move(s), fast_settings().mesh));
  const Camera ref_cam = orbit_camera({0, 0, 0}, 4.0, 0, kSize, kSize, kFocal);
  const Camera cam = orbit_camera({0, 0, 0}, 4.0, 8, kSize, kSize, kFocal);
  Prepared p = predict(*scene, ref_cam, cam, kDefaultTolerance);

  auto sphere_t = [&](const Vec3& o, const Vec3& d) {
    const Vec3 oc = o - sc;
    const double a = dot(d, d), b = dot(oc, d), c = dot(oc, oc) - sr * sr;
    const double disc = b * b - a * c;
    return disc < 0 ? INFINITY : (-b - std::sqrt(disc)) / a;
  };
  // 0 background, 1 plane (visible in the reference), 2 plane disoccluded, 3 sphere, 4 sphere
  // where the reference sees it at a grazing angle: its depth there changes faster than the
  // tolerance allows between neighbouring pixels, so a possible hit is right.
  std::vector<int> truth(kSize * kSize, 0);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const Vec3 d = cam.pixel_ray(x, y);
      const double ts = sphere_t(cam.position, d);
      const double tp = d.z < 0 ? -cam.position.z / d.z : INFINITY;
      const Vec3 X = cam.position + d * tp;
      int& t = truth[static_cast<size_t>(y) * kSize + x];
      if (ts < tp) {
        const Vec3 X = cam.position + d * ts;
        const double facing = std::fabs(dot(normalize(X - sc), normalize(X - ref_cam.position)));
        t = facing < 0.35 ? 4 : 3;
      } else if (std::isfinite(tp) && std::fabs(X.x) < 1 && std::fabs(X.y) < 1)
        t = sphere_t(ref_cam.position, X - ref_cam.position) < 1.0 ? 2 : 1;
    }
  auto at = [&](int x, int y) {
    return truth[static_cast<size_t>(std::clamp(y, 0, kSize - 1)) * kSize +
                 std::clamp(x, 0, kSize - 1)];
  };
  int disoccluded = 0, missed = 0, stray = 0, possible = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const bool is_possible =
          p.frame.extraction.cls[static_cast<size_t>(y) * kSize + x] == PixelClass::kPossibleHit;
      possible += is_possible;
      // Interior of the disoccluded band: must be possible hits.
      bool interior = true, near_band_or_edge = false;
      for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) interior = interior && at(x + i, y + j) == 2;
      for (int j = -2; j <= 2; ++j)
        for (int i = -2; i <= 2; ++i) {
          const int t = at(x + i, y + j);
          near_band_or_edge =
              near_band_or_edge || t == 2 || t == 4 || (t != at(x, y) && t != 4 && at(x, y) != 4);
        }
      if (interior) {
        ++disoccluded;
        missed += !is_possible;
      }
      // Elsewhere possible hits may only sit at the band's rim or at silhouettes.
      if (is_possible && !near_band_or_edge) {
        ++stray;
        ADD_FAILURE() << "possible hit away from the band at (" << x << ", " << y << "), truth "
                      << at(x, y);
      }
    }
  EXPECT_GT(disoccluded, 20);
  EXPECT_EQ(missed, 0);
  EXPECT_EQ(stray, 0);
  EXPECT_LT(possible, kSize * kSize / 10);
}

TEST(Classification, LargerToleranceNeverGivesMoreResidual) {
  auto scene = make_builtin_mesh(fast_settings().mesh);
  const Aabb b = scene->bounds();
  const Camera ref_cam = orbit_camera(b.center(), 2.6 * b.radius(), 0, 96, 96, 110);
  const Camera cam = orbit_camera(b.center(), 2.5 * b.radius(), 6, 96, 96, 110);
  size_t last = SIZE_MAX, first = 0;
  for (double tol : {0.0005, 0.002, 0.01, 0.02, 0.05, 0.2, 1.0}) {
    Prepared p = predict(*scene, ref_cam, cam, tol);
    const size_t n = p.frame.extraction.possible_hits.size();
    if (last == SIZE_MAX) first = n;
    EXPECT_LE(n, last) << "tolerance " << tol;
    last = n;
  }
  EXPECT_LT(last, first);
}

}  // namespace
}  // namespace ibrac

namespace ibrac {
namespace {

// Every faster traversal equals the plain walk, pixel for pixel (the plain walk is the oracle).
TEST(Traversal, HierarchicalEqualsPlainOnBothBuiltinScenes) {
  const RenderSettings settings = coarse_settings();
  for (auto scene : {make_builtin_mesh(settings.mesh), make_builtin_volume(settings.volume)}) {
    const Aabb b = scene->bounds();
    const WalkParams params{stream_bounds(b), kDefaultTolerance, scene->background()};
    const Camera ref_cam = orbit_camera(b.center(), 2.6 * b.radius(), 0, 96, 80, 100);
    const Reference ref = render_reference(*scene, ref_cam, params, 0);
    const ReferenceProjection proj(ref_cam);
    int compared = 0;
    for (double deg : {0.0, 1.0, 3.0, 9.0, 25.0, -40.0, 90.0, 180.0}) {
      for (double dist : {2.6, 1.6, 0.7}) {
        const Camera cam = orbit_camera(b.center(), dist * b.radius(), deg, 96, 80, 100);
        for (int y = 0; y < cam.height; ++y)
          for (int x = 0; x < cam.width; ++x) {
            const WalkResult a = walk_pixel(ref, proj, params, cam, x, y, Traversal::kPlain);
            const WalkResult h = walk_pixel(ref, proj, params, cam, x, y, Traversal::kHierarchical);
            ASSERT_EQ(a.cls, h.cls) << deg << " " << dist << " (" << x << "," << y << ")";
            ASSERT_EQ(a.reason, h.reason);
            ASSERT_EQ(a.has_estimate, h.has_estimate);
            ASSERT_EQ(a.color, h.color);
            ASSERT_EQ(std::memcmp(&a.depth, &h.depth, sizeof(double)), 0);
            ++compared;
          }
      }
    }
    EXPECT_EQ(compared, 24 * 96 * 80);
  }
}

// checkasm style: extract()'s fast path (kHierarchical: per-frame rays, specialised interior
// samples, the pyramid's skips) against the plain walk of each pixel, on both built-in scenes,
// small and large camera steps, near and far.
TEST(Traversal, FastExtractEqualsThePlainWalkPixelForPixel) {
  const RenderSettings settings = coarse_settings();
  for (auto scene : {make_builtin_mesh(settings.mesh), make_builtin_volume(settings.volume)}) {
    const Aabb b = scene->bounds();
    const WalkParams params{stream_bounds(b), kDefaultTolerance, scene->background()};
    const Camera ref_cam = orbit_camera(b.center(), 2.6 * b.radius(), 0, 96, 80, 100);
    const Reference ref = render_reference(*scene, ref_cam, params, 0);
    const ReferenceProjection proj(ref_cam);
    int compared = 0, crossings = 0;
    for (double deg : {0.5, 2.0, 10.0, 30.0, -40.0, 180.0}) {
      for (double dist : {2.6, 1.2}) {
        // Frames of an even and an odd width (a chunk's end inside a vector).
        const Camera cam =
            orbit_camera(b.center(), dist * b.radius(), deg, dist > 2 ? 96 : 93, 80, 100);
        // Every set-up kernel of segment_lanes.h that this machine has.
        for (const SegmentKernel kernel : {SegmentKernel::kScalar, SegmentKernel::kVec2,
                                           SegmentKernel::kVec4, SegmentKernel::kVec4Generic}) {
          if (!segment_kernel_available(kernel)) continue;
          Extraction ex;
          extract_with_kernel(kernel, ref, params, cam, 2, &ex, Traversal::kHierarchical);
          for (int y = 0; y < cam.height; ++y)
            for (int x = 0; x < cam.width; ++x) {
              const size_t i = static_cast<size_t>(y) * cam.width + x;
              const WalkResult a = walk_pixel(ref, proj, params, cam, x, y, Traversal::kPlain);
              ASSERT_EQ(a.cls, ex.cls[i]) << deg << " " << dist << " (" << x << "," << y << ")";
              ASSERT_EQ(a.reason, ex.reason[i]);
              ASSERT_EQ(a.has_estimate, ex.has_estimate[i] != 0);
              ASSERT_EQ(a.color, ex.color[i]);
              const double depth = a.has_estimate ? a.depth : INFINITY;
              ASSERT_EQ(std::memcmp(&depth, &ex.depth[i], sizeof(double)), 0);
              crossings += a.has_estimate;
              ++compared;
            }
        }
      }
    }
    EXPECT_GE(compared, 6 * (96 + 93) * 80);
    EXPECT_GT(crossings, compared / 10);  // the crossings, not only misses, were compared
  }
}

}  // namespace
}  // namespace ibrac
