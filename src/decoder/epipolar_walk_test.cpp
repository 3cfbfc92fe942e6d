// R_I (bitstream.md section 6) on synthetic references whose answer is known in closed form: the
// references are made here by intersecting each pixel's ray with planes, with no renderer, and
// every pixel of a new view is checked against the same intersection: a plane is a definite hit
// where the reference saw it (at the right depth, with the right color) and a definite miss
// beside it; a step in depth leaves its unseen wall as possible hits.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "decoder/epipolar_walk.h"
#include "decoder/possible_hits.h"
#include "decoder/row_pool.h"
#include "decoder/synthetic_reference_test_util.h"
#include "decoder/walk_plain.h"

namespace ibrac {
namespace {

constexpr int kSize = 96;
constexpr double kFocal = 96;
constexpr int kDepthBits = 12;
constexpr double kTolerance = 0.05;
const Rgb8 kBackground{10, 10, 10};

// kHidden: nothing, but the ray passes behind a surface the reference saw, so the reference
// cannot know that there is nothing there; kNearHidden: within a reference pixel of that.
enum Surface { kNothing = 0, kNear = 1, kFar = 2, kWall = 3, kHidden = 4, kNearHidden = 5 };

struct Hit {
  Surface surface = kNothing;
  double t = INFINITY;  // view depth along the camera's ray (dot(d, forward) == 1)
  Vec3 point;
};

// Rectangles: the plane z = near_z over x in [-1.2, split_x), a wall x = split_x between the two
// heights, and the plane z = far_z over x in [split_x, 1.2]; all for |y| <= 1.2. With near_z ==
// far_z it is one plane and the wall has no height.
struct PlaneScene {
  double near_z = 0, far_z = 0, split_x = 0;

  Hit intersect(const Vec3& o, const Vec3& d) const {
    Hit best;
    auto consider = [&](Surface s, double t) {
      if (!(t > 0) || t >= best.t) return;
      const Vec3 p = o + d * t;
      if (std::fabs(p.y) > 1.2) return;
      const bool ok = s == kNear ? p.x >= -1.2 && p.x < split_x
                      : s == kFar
                          ? p.x >= split_x && p.x <= 1.2
                          : p.z >= std::min(near_z, far_z) && p.z <= std::max(near_z, far_z);
      if (ok) best = {s, t, p};
    };
    if (d.z != 0) {
      consider(kNear, (near_z - o.z) / d.z);
      consider(kFar, (far_z - o.z) / d.z);
    }
    if (d.x != 0 && near_z != far_z) consider(kWall, (split_x - o.x) / d.x);
    return best;
  }
};

// A color that changes linearly over the planes and is never the background.
Rgb8 surface_color(const Vec3& p) {
  auto channel = [](double v) {
    return static_cast<uint8_t>(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
  };
  return {channel(128 + 60 * p.x), channel(128 + 60 * p.y), channel(90 + 100 * p.z)};
}

WalkParams params() {
  return {Aabb{{-1.5, -1.5, -0.5}, {1.5, 1.5, 0.5}}, kTolerance, kBackground, kDepthBits};
}

Camera reference_camera() {
  return look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
}

// Two extractions of one frame are the same, bit for bit: classes, reasons, colours, estimates,
// possible hits and depths (as doubles, so memcmp).
void expect_same_extraction(const Extraction& got, const Extraction& want,
                            const std::string& what) {
  EXPECT_EQ(got.cls, want.cls) << what;
  EXPECT_EQ(got.reason, want.reason) << what;
  EXPECT_EQ(got.color.pixels, want.color.pixels) << what;
  EXPECT_EQ(got.has_estimate, want.has_estimate) << what;
  EXPECT_EQ(got.possible_hits, want.possible_hits) << what;
  ASSERT_EQ(got.depth.size(), want.depth.size()) << what;
  EXPECT_EQ(std::memcmp(got.depth.data(), want.depth.data(), got.depth.size() * sizeof(double)), 0)
      << what;
}

// The reference a decoder would hold after an I-frame of this view of the scene.
Reference make_reference(const PlaneScene& scene, const Camera& cam) {
  return testing::synthetic_reference(
      cam, params(), [&](int x, int y) -> std::optional<testing::SurfaceSample> {
        const Hit h = scene.intersect(cam.position, cam.pixel_ray(x, y));
        if (h.surface == kNothing) return std::nullopt;
        return testing::SurfaceSample{h.t, surface_color(h.point)};
      });
}

// What each pixel of `cam` sees, and whether its 5x5 neighbourhood sees the same surface
// (pixels at outlines may go either way: the reference's pixels are an area, the truth a point).
struct Truth {
  std::vector<Hit> hits;
  std::vector<uint8_t> interior;
};

// Would the reference have seen something in front of point p? Exactly (kHidden), or at one of
// the 3x3 reference pixels around p's projection (kNearHidden): the reference's pixels are areas,
// so a ray passing within a pixel of an outline there may go either way.
Surface hidden_from_reference(const PlaneScene& scene, const Vec3& p) {
  const Camera ref = reference_camera();
  if (scene.intersect(ref.position, p - ref.position).t < 1) return kHidden;
  const Vec3 v = ref.to_view(p);
  const double u = 0.5 * kSize + kFocal * v.x / v.z, w = 0.5 * kSize - kFocal * v.y / v.z;
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) {
      const int px = static_cast<int>(std::floor(u)) + i, py = static_cast<int>(std::floor(w)) + j;
      if (px < 0 || py < 0 || px >= kSize || py >= kSize) continue;
      if (scene.intersect(ref.position, ref.pixel_ray(px, py)).t < v.z) return kNearHidden;
    }
  return kNothing;
}

Truth truth_for(const PlaneScene& scene, const Camera& cam) {
  Truth t;
  const Aabb box = params().bounds;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const Vec3 d = cam.pixel_ray(x, y);
      Hit h = scene.intersect(cam.position, d);
      // A ray that meets nothing, sampled densely inside the box (depths up to 12 cover it
      // from every camera here).
      for (int k = 1; k <= 1200 && h.surface == kNothing; ++k) {
        const Vec3 p = cam.position + d * (0.01 * k);
        if (box.contains(p)) h.surface = hidden_from_reference(scene, p);
      }
      t.hits.push_back(h);
    }
  t.interior.assign(t.hits.size(), 0);
  for (int y = 2; y < kSize - 2; ++y)
    for (int x = 2; x < kSize - 2; ++x) {
      bool same = true;
      const Surface s = t.hits[static_cast<size_t>(y) * kSize + x].surface;
      for (int j = -2; j <= 2; ++j)
        for (int i = -2; i <= 2; ++i)
          same = same && t.hits[static_cast<size_t>(y + j) * kSize + x + i].surface == s;
      t.interior[static_cast<size_t>(y) * kSize + x] = same;
    }
  return t;
}

// Checks every interior pixel of `cam` against the truth; returns how many of each surface.
std::array<int, 6> check_view(const PlaneScene& scene, const Camera& cam) {
  const Reference ref = make_reference(scene, reference_camera());
  Extraction ex;
  extract(ref, params(), cam, 2, &ex);
  const Truth truth = truth_for(scene, cam);
  std::array<int, 6> counted{};
  for (size_t i = 0; i < truth.hits.size(); ++i) {
    if (!truth.interior[i]) continue;
    const Hit& h = truth.hits[i];
    const std::string where =
        "pixel (" + std::to_string(i % kSize) + ", " + std::to_string(i / kSize) + ")";
    ++counted[h.surface];
    switch (h.surface) {
      case kNothing:
        EXPECT_EQ(ex.cls[i], PixelClass::kDefiniteMiss) << where;
        EXPECT_EQ(ex.color[i], kBackground) << where;
        break;
      case kNear:
      case kFar: {
        EXPECT_EQ(ex.cls[i], PixelClass::kDefiniteHit) << where;
        // 12-bit codes over the box's depth range: far finer than 0.2% at these depths.
        EXPECT_NEAR(ex.depth[i], h.t, 2e-3 * h.t) << where;
        const Rgb8 want = surface_color(h.point), got = ex.color[i];
        EXPECT_LE(std::abs(got.r - want.r), 1) << where;
        EXPECT_LE(std::abs(got.g - want.g), 1) << where;
        EXPECT_LE(std::abs(got.b - want.b), 1) << where;
        break;
      }
      case kWall:
        EXPECT_EQ(ex.cls[i], PixelClass::kPossibleHit) << where;
        EXPECT_EQ(ex.reason[i], PossibleReason::kDepthJump) << where;
        break;
      case kHidden:
        EXPECT_EQ(ex.cls[i], PixelClass::kPossibleHit) << where;
        break;
      case kNearHidden:
        break;
    }
  }
  return counted;
}

TEST(SyntheticReference, PlaneIsADefiniteHitWhereSeenAndAMissBeside) {
  const PlaneScene plane;  // z = 0 over [-1.2, 1.2]^2
  for (const Camera& cam :
       {look_at({0.5, 0.3, 4.4}, {0.1, -0.1, 0}, {0, 1, 0}, kFocal, kSize, kSize),
        look_at({-1.2, 0.8, 4.0}, {0, 0, 0}, {0.1, 1, 0}, kFocal * 0.9, kSize, kSize)}) {
    const std::array<int, 6> n = check_view(plane, cam);
    EXPECT_GT(n[kNear], 800);
    EXPECT_GT(n[kNothing], 500);
  }
}

TEST(SyntheticReference, StepLeavesItsUnseenWallAsPossibleHits) {
  // The reference looks straight down at the step's edge, so it never saw the wall; a camera
  // moved to +x sees the wall between the two levels, which R_I must leave to R_M.
  const PlaneScene step{0.4, -0.4, 0.0};
  const Camera cam = look_at({2.5, 0.2, 5}, {0.3, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
  const std::array<int, 6> n = check_view(step, cam);
  EXPECT_GT(n[kNear], 500);
  EXPECT_GT(n[kFar], 500);
  EXPECT_GT(n[kWall], 40);
}

TEST(SyntheticReference, ReferenceCameraGivesTheReferenceItself) {
  // Section 6.0: no walk, every pixel as the reference has it.
  const Reference ref = make_reference({0.4, -0.4, 0.0}, reference_camera());
  Extraction ex;
  extract(ref, params(), reference_camera(), 1, &ex);
  for (size_t i = 0; i < ref.depth_code.size(); ++i) {
    ASSERT_EQ(ex.cls[i], ref.depth_code[i] ? PixelClass::kDefiniteHit : PixelClass::kDefiniteMiss)
        << i;
    ASSERT_EQ(ex.color[i], ref.color[i]) << i;
  }
  EXPECT_TRUE(ex.possible_hits.empty());
}

TEST(SyntheticReference, ThreadsAndTraversalNeverChangeTheResult) {
  const Reference ref = make_reference({0.4, -0.4, 0.0}, reference_camera());
  const Camera cam = look_at({2.5, 0.2, 5}, {0.3, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
  Extraction want;
  extract(ref, params(), cam, 1, &want, Traversal::kPlain);
  for (const Traversal traversal : {Traversal::kPlain, Traversal::kHierarchical})
    for (const int threads : {1, 2, 5}) {
      Extraction got;
      extract(ref, params(), cam, threads, &got, traversal);
      expect_same_extraction(got, want, std::to_string(threads) + " threads");
    }
}

// checkasm style: extract()'s fast path against the plain walk of each pixel, on the step and
// the plane, from cameras near and far, moved a little and a lot, one of them straight above
// (axis-aligned rays, zero ray components).
TEST(SyntheticReference, FastExtractEqualsThePlainWalkPixelForPixel) {
  const Camera ref_cam = reference_camera();
  const ReferenceProjection proj(ref_cam);
  int compared = 0;
  for (const PlaneScene& scene : {PlaneScene{0.4, -0.4, 0.0}, PlaneScene{}}) {
    const Reference ref = make_reference(scene, ref_cam);
    for (const Camera& cam :
         {look_at({2.5, 0.2, 5}, {0.3, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize),
          look_at({0.1, 0, 5}, {0, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize),
          look_at({0, 0, 2}, {0, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize),
          look_at({-1.2, 0.8, 4.0}, {0, 0, 0}, {0.1, 1, 0}, kFocal * 0.9, kSize, kSize),
          look_at({4, -3, 1}, {0, 0, 0}, {0, 0, 1}, kFocal, kSize, kSize)}) {
      Extraction ex;
      extract(ref, params(), cam, 2, &ex, Traversal::kHierarchical);
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          const size_t i = static_cast<size_t>(y) * kSize + x;
          const WalkResult a = walk_pixel(ref, proj, params(), cam, x, y, Traversal::kPlain);
          ASSERT_EQ(a.cls, ex.cls[i]) << "(" << x << "," << y << ")";
          ASSERT_EQ(a.reason, ex.reason[i]);
          ASSERT_EQ(a.has_estimate, ex.has_estimate[i] != 0);
          ASSERT_EQ(a.color, ex.color[i]);
          const double depth = a.has_estimate ? a.depth : INFINITY;
          ASSERT_EQ(std::memcmp(&depth, &ex.depth[i], sizeof(double)), 0);
          ++compared;
        }
    }
  }
  EXPECT_EQ(compared, 10 * kSize * kSize);
}

// The lane kernels available here, the plain-compiled 2-lane one first; kScalar (no lanes) too
// where asked. kVec4Generic is WebAssembly SIMD128's kernel compiled for x86-64's baseline: the
// browser's lanes code, tested here.
std::vector<SegmentKernel> kernels(bool with_scalar = false) {
  std::vector<SegmentKernel> k;
  if (with_scalar) k.push_back(SegmentKernel::kScalar);
  for (const SegmentKernel c :
       {SegmentKernel::kVec2, SegmentKernel::kVec4, SegmentKernel::kVec4Generic})
    if (segment_kernel_available(c)) k.push_back(c);
  return k;
}

// A reference of random depth codes (a fifth of them background) and random colors, some
// translucent: crossings, depth jumps and grazing exits everywhere. Zoomed in, so that it sees
// only the middle of the bounds and many rays start outside its view (6.2's unseen start).
Reference random_reference(uint32_t seed) {
  const WalkParams p = params();
  std::mt19937 rng(seed);
  Reference ref;
  ref.camera = look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 3 * kFocal, kSize, kSize);
  ref.color = ColorImage(kSize, kSize, kBackground);
  ref.depth_code.assign(static_cast<size_t>(kSize) * kSize, 0);
  std::uniform_int_distribution<int> code(1, (1 << kDepthBits) - 1), byte(0, 255), fifth(0, 4);
  for (size_t i = 0; i < ref.depth_code.size(); ++i) {
    if (fifth(rng) != 0) ref.depth_code[i] = static_cast<uint16_t>(code(rng));
    if (fifth(rng) != 0)
      ref.color.pixels[i] = {static_cast<uint8_t>(byte(rng)), static_cast<uint8_t>(byte(rng)),
                             static_cast<uint8_t>(byte(rng))};
  }
  finish_reference(p.bounds, kBackground, kDepthBits, &ref);
  return ref;
}

// New cameras for the kernel tests: moved a little and a lot, one axis-aligned (zero ray
// components), one inside the bounds, and odd sizes so that chunks end inside a vector.
std::vector<Camera> kernel_cameras() {
  return {look_at({2.5, 0.2, 5}, {0.3, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize),
          look_at({0.1, 0, 5}, {0, 0, 0}, {0, 1, 0}, kFocal, 61, 37),
          look_at({0, 0, 2}, {0, 0, 0}, {0, 1, 0}, kFocal, 95, 33),
          look_at({-1.2, 0.8, 4.0}, {0, 0, 0}, {0.1, 1, 0}, kFocal * 0.9, 67, 67),
          look_at({4, -3, 1}, {0, 0, 0}, {0, 0, 1}, kFocal, kSize, kSize),
          look_at({0.3, 0.2, 0.1}, {0, 0, -1}, {0, 1, 0}, kFocal, 45, 45)};
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

// The pyramid's bound without loops (max_inv_over_2x2) against the plain loop over the level's
// blocks, for boxes of every span from 1 to 80 pixels (every level, the coarsest's loop
// included) at every alignment, the other side's span near it (boxes that straddle blocks on
// both axes), over a reference of random depths everywhere (so that neighbouring blocks differ)
// with a few translucent pixels (+inf blocks).
TEST(SegmentLanes, PyramidBoundEqualsThePlainLoop) {
  constexpr int w = 96, h = 80;
  std::mt19937 rng(3);
  Reference ref;
  ref.camera = look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, kFocal, w, h);
  ref.color = ColorImage(w, h, kBackground);
  ref.depth_code.resize(static_cast<size_t>(w) * h);
  for (size_t i = 0; i < ref.depth_code.size(); ++i) {
    const bool translucent = rng() % 500 == 0;  // colour without depth
    ref.depth_code[i] =
        translucent ? 0 : static_cast<uint16_t>(1 + rng() % ((1u << kDepthBits) - 1));
    if (translucent) ref.color.pixels[i] = Rgb8{1, 2, 3};
  }
  finish_reference(params().bounds, kBackground, kDepthBits, &ref);
  int compared = 0, differ = 0;
  for (int span_x = 1; span_x <= 80; ++span_x)
    for (int trial = 0; trial < 60; ++trial) {
      const int span_y = std::clamp(span_x + static_cast<int>(rng() % 9) - 4, 1, h);
      const int x0 = static_cast<int>(rng() % static_cast<uint32_t>(w - span_x + 1));
      const int y0 = static_cast<int>(rng() % static_cast<uint32_t>(h - span_y + 1));
      const int x1 = x0 + span_x - 1, y1 = y0 + span_y - 1;
      const double bound = walk_internal::max_inv_over(ref, x0, x1, y0, y1);
      ASSERT_TRUE(same_bits(walk_internal::max_inv_over_2x2(ref, x0, x1, y0, y1), bound))
          << x0 << ".." << x1 << " x " << y0 << ".." << y1;
      // Blocks differ: the bound of the box's last pixel alone is often below the box's.
      differ += walk_internal::max_inv_over(ref, x1, x1, y1, y1) < bound;
      ++compared;
    }
  EXPECT_EQ(compared, 80 * 60);
  EXPECT_GT(differ, compared / 4);
}

// checkasm style: every lane of every kernel against the plain set-up of its pixel, for chunks
// of every length from 1 to kLaneChunk (the tails of 2- and 4-lane vectors) at varying offsets.
TEST(SegmentLanes, EveryKernelEqualsThePlainSetUpLaneForLane) {
  const Reference refs[] = {make_reference({0.4, -0.4, 0.0}, reference_camera()),
                            random_reference(7)};
  int walks = 0, states[3] = {};
  for (const Reference& ref : refs)
    for (const Camera& cam : kernel_cameras())
      for (const SegmentKernel kernel : kernels())
        for (int y = 0; y < cam.height; ++y) {
          const int count = 1 + (y * 7) % std::min(kLaneChunk, cam.width);
          const int x0 = (y * 13) % (cam.width - count + 1);
          SegmentLanes got, want;
          lane_segment_setup(kernel, ref, params(), cam, x0, y, count, &got);
          for (int k = 0; k < count; ++k) {
            const LaneState s = plain_segment_setup(ref, params(), cam, x0 + k, y, &want, k);
            const std::string where = "kernel " + std::to_string(static_cast<int>(kernel)) +
                                      " pixel (" + std::to_string(x0 + k) + ", " +
                                      std::to_string(y) + ")";
            ASSERT_EQ(got.state_of(k), s) << where;
            ++states[static_cast<int>(s)];
            if (s != LaneState::kWalk) continue;
            ++walks;
            for (const auto field :
                 {&SegmentLanes::t1, &SegmentLanes::ta, &SegmentLanes::tb, &SegmentLanes::wa,
                  &SegmentLanes::wb, &SegmentLanes::ra, &SegmentLanes::rb, &SegmentLanes::ua,
                  &SegmentLanes::va, &SegmentLanes::ub, &SegmentLanes::vb, &SegmentLanes::du,
                  &SegmentLanes::dv})
              ASSERT_TRUE(same_bits((got.*field)[k], (want.*field)[k]))
                  << where << ": " << (got.*field)[k] << " vs " << (want.*field)[k];
          }
        }
  // Every outcome of 6.1-6.2 was compared, not only walks.
  EXPECT_GT(states[0], 100);
  EXPECT_GT(states[1], 100);
  EXPECT_GT(walks, 1000);
}

// The whole fast path with each kernel against the plain walk of each pixel, on a random
// reference and the step, with odd frame widths.
TEST(SegmentLanes, FastExtractWithEveryKernelEqualsThePlainWalk) {
  const Reference refs[] = {random_reference(11),
                            make_reference({0.4, -0.4, 0.0}, reference_camera())};
  int compared = 0, crossings = 0, listed_hits = 0;
  // Every way a walk ends, counted over the pixels compared: the lane walk of the AVX2 rows
  // (and the scalar walks) leave it by each of them, so each must have been compared (grazing
  // exits are the rarest: one pixel per kernel here; Traversal.* has more on the built-in scenes).
  int reasons[kPossibleReasonCount] = {};
  for (const Reference& ref : refs)
    for (const Camera& cam : kernel_cameras())
      for (const SegmentKernel kernel : kernels(true)) {
        const ReferenceProjection proj(ref.camera);
        Extraction ex;
        extract_with_kernel(kernel, ref, params(), cam, 2, &ex);
        // The list of possible hits, gathered in the rows' calls, is the plain rebuild's.
        Extraction listed = ex;
        rebuild_possible_hits(&listed);
        ASSERT_EQ(ex.possible_hits, listed.possible_hits) << static_cast<int>(kernel);
        listed_hits += static_cast<int>(ex.possible_hits.size());
        for (int y = 0; y < cam.height; ++y)
          for (int x = 0; x < cam.width; ++x) {
            const size_t i = static_cast<size_t>(y) * cam.width + x;
            const WalkResult a = walk_pixel(ref, proj, params(), cam, x, y, Traversal::kPlain);
            ASSERT_EQ(a.cls, ex.cls[i]) << static_cast<int>(kernel) << " (" << x << "," << y << ")";
            ASSERT_EQ(a.reason, ex.reason[i]);
            ASSERT_EQ(a.has_estimate, ex.has_estimate[i] != 0);
            ASSERT_EQ(a.color, ex.color[i]);
            ASSERT_TRUE(same_bits(a.has_estimate ? a.depth : INFINITY, ex.depth[i]));
            crossings += a.has_estimate;
            ++reasons[static_cast<int>(a.reason)];
            ++compared;
          }
      }
  EXPECT_GT(crossings, compared / 20);
  EXPECT_GT(listed_hits, compared / 100);
  for (const PossibleReason r :
       {PossibleReason::kNone, PossibleReason::kBehindAtStart, PossibleReason::kDepthJump,
        PossibleReason::kLeftReference, PossibleReason::kUnseenStart, PossibleReason::kGrazingExit,
        PossibleReason::kTranslucent})
    EXPECT_GT(reasons[static_cast<int>(r)], 0) << possible_reason_name(r);
}

// Long segments (the camera 10 to 30 degrees from the reference, frames of 200 pixels: walks of
// up to a few hundred samples), where the fast walks skip with skip_in_front's descents and the
// lanes leave and re-enter their loop: every kernel against the plain walk, pixel for pixel. The
// reference: spheres in front of a back plane that covers part of the view, with a translucent
// patch (colour without depth) beside them, so that long walks pass close in front of surfaces,
// over translucent pixels, and cross surfaces after long stretches in front.
TEST(SegmentLanes, LongSegmentsWithEveryKernelEqualThePlainWalk) {
  WalkParams p = params();
  p.bounds = Aabb{{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}};  // deep: long segments
  struct Sphere {
    Vec3 c;
    double r;
  };
  const Sphere spheres[] = {{{-0.5, 0.3, 0.1}, 0.35},
                            {{0.4, -0.2, 0.0}, 0.4},
                            {{0.1, 0.6, -0.2}, 0.2},
                            {{0.9, 0.7, 0.2}, 0.15}};
  const Camera ref_cam = look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 256, 256, 256);
  Reference ref = testing::synthetic_reference(
      ref_cam, p, [&](int x, int y) -> std::optional<testing::SurfaceSample> {
        const Vec3 o = ref_cam.position, d = ref_cam.pixel_ray(x, y);
        double best = INFINITY;
        for (const Sphere& s : spheres) {
          const Vec3 oc = o - s.c;
          const double a = dot(d, d), b = dot(oc, d), c = dot(oc, oc) - s.r * s.r;
          const double disc = b * b - a * c;
          if (disc >= 0) best = std::min(best, (-b - std::sqrt(disc)) / a);
        }
        const double t_plane = (-0.4 - o.z) / d.z;  // the back plane z = -0.4 over x < 0.6
        if (t_plane > 0 && (o + d * t_plane).x < 0.6) best = std::min(best, t_plane);
        if (!(best < INFINITY)) return std::nullopt;
        return testing::SurfaceSample{best, surface_color(o + d * best)};
      });
  // The translucent patch: colour, no depth, on background pixels of the right part.
  for (int y = 150; y < 190; ++y)
    for (int x = 200; x < 240; ++x) {
      const size_t i = static_cast<size_t>(y) * 256 + x;
      if (ref.depth_code[i] == 0) ref.color.pixels[i] = {200, 40, 40};
    }
  finish_reference(p.bounds, kBackground, kDepthBits, &ref);
  const ReferenceProjection proj(ref.camera);
  int compared = 0, long_walks = 0, crossings = 0;
  int reasons[kPossibleReasonCount] = {};
  for (const double degrees : {10.0, 20.0, 30.0, -25.0})
    for (const double distance : {5.0, 4.0}) {
      const double a = degrees * 3.14159265358979 / 180;
      const Camera cam =
          look_at({distance * std::sin(a), 0.3 * (distance - 4), distance * std::cos(a)}, {0, 0, 0},
                  {0, 1, 0}, 200, 200, 197);
      std::vector<WalkResult> plain(static_cast<size_t>(cam.width) * cam.height);
      for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
          plain[static_cast<size_t>(y) * cam.width + x] =
              walk_pixel(ref, proj, p, cam, x, y, Traversal::kPlain);
          SegmentLanes g;
          if (plain_segment_setup(ref, p, cam, x, y, &g, 0) == LaneState::kWalk &&
              std::max(std::fabs(g.du[0]), std::fabs(g.dv[0])) > 64)
            ++long_walks;
        }
      for (const SegmentKernel kernel : kernels(true)) {
        Extraction ex;
        extract_with_kernel(kernel, ref, p, cam, 2, &ex);
        for (size_t i = 0; i < plain.size(); ++i) {
          const WalkResult& w = plain[i];
          const std::string where = std::to_string(degrees) + " deg, kernel " +
                                    std::to_string(static_cast<int>(kernel)) + ", pixel " +
                                    std::to_string(i);
          ASSERT_EQ(w.cls, ex.cls[i]) << where;
          ASSERT_EQ(w.reason, ex.reason[i]) << where;
          ASSERT_EQ(w.has_estimate, ex.has_estimate[i] != 0) << where;
          ASSERT_EQ(w.color, ex.color[i]) << where;
          ASSERT_TRUE(same_bits(w.has_estimate ? w.depth : INFINITY, ex.depth[i])) << where;
          crossings += w.has_estimate;
          ++reasons[static_cast<int>(w.reason)];
          ++compared;
        }
      }
    }
  // Long walks, crossings and every end of a walk in front were compared.
  EXPECT_GT(long_walks, 8 * 200 * 197 / 8);  // 58,575 (of 315,200) longer than 64 pixels
  EXPECT_GT(crossings, compared / 10);
  for (const PossibleReason r :
       {PossibleReason::kNone, PossibleReason::kDepthJump, PossibleReason::kTranslucent})
    EXPECT_GT(reasons[static_cast<int>(r)], 0) << possible_reason_name(r);
}

TEST(SyntheticReference, AnInjectedRunnerGetsEveryBandOnceAndChangesNothing) {
  const Reference ref = make_reference({0.4, -0.4, 0.0}, reference_camera());
  const Camera cam = look_at({2.5, 0.2, 5}, {0.3, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
  Extraction want;
  extract(ref, params(), cam, 1, &want);
  // A runner that runs the tasks backwards on the calling thread, counting them.
  int tasks = 0;
  const TaskRunner backwards = [&](int count, const std::function<void(int)>& task) {
    tasks += count;
    for (int i = count - 1; i >= 0; --i) task(i);
  };
  Extraction got;
  extract(ref, params(), cam, RowRunner(backwards), &got);
  EXPECT_EQ(tasks, (kSize + kRowBand - 1) / kRowBand);
  expect_same_extraction(got, want, "tasks run backwards");

  std::vector<int> rows(37, 0);  // not a multiple of the band
  parallel_rows(37, RowRunner(backwards), [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) ++rows[static_cast<size_t>(y)];
  });
  EXPECT_EQ(rows, std::vector<int>(37, 1));
}

// The WebAssembly Worker's pool (decoder/row_pool.h): every task exactly once, job after job
// (the pool is reused for every R_I pass of a stream), whatever the counts and thread numbers.
TEST(RowPool, RunsEveryTaskOnceJobAfterJob) {
  for (const int threads : {1, 2, 4}) {
    RowPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int round = 0; round < 50; ++round)
      for (const int count : {0, 1, 2, 7, 64, 301}) {
        std::vector<std::atomic<int>> ran(static_cast<size_t>(count));
        pool.run(count, [&](int i) { ran[static_cast<size_t>(i)].fetch_add(1); });
        for (int i = 0; i < count; ++i)
          ASSERT_EQ(ran[static_cast<size_t>(i)].load(), 1)
              << threads << " threads, round " << round << ", task " << i << " of " << count;
      }
  }
}

TEST(RowPool, SplitsTheWorkOverItsThreads) {
  // Tasks that wait until a second thread has joined: a pool of 2 that ran everything on the
  // caller would never finish them (the test's timeout fails it).
  RowPool pool(2);
  std::atomic<int> started{0};
  std::mutex mu;
  std::set<std::thread::id> ids;
  pool.run(2, [&](int) {
    started.fetch_add(1);
    while (started.load() < 2) std::this_thread::yield();
    std::lock_guard<std::mutex> lock(mu);
    ids.insert(std::this_thread::get_id());
  });
  EXPECT_EQ(ids.size(), 2u);
}

TEST(SyntheticReference, ThePoolsRowsGiveThePlainWalksBits) {
  const Reference ref = make_reference({0.4, -0.4, 0.0}, reference_camera());
  const Camera cam = look_at({2.5, 0.2, 5}, {0.3, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
  Extraction want;
  extract(ref, params(), cam, 1, &want, Traversal::kPlain);
  for (const int threads : {2, 3}) {
    RowPool pool(threads);
    for (int pass = 0; pass < 3; ++pass) {  // the same pool, pass after pass
      Extraction got;
      extract(ref, params(), cam, RowRunner(pool.runner()), &got);
      expect_same_extraction(got, want, std::to_string(threads) + " threads");
    }
  }
}

}  // namespace
}  // namespace ibrac
