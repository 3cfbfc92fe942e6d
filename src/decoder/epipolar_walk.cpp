// The epipolar walk: docs/bitstream.md section 6 is the normative description; the step
// numbers below refer to it.
#include "decoder/epipolar_walk.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "base/check.h"
#include "decoder/parallel_rows.h"
#include "decoder/possible_hits.h"

// GCC warns that a 32-byte vector passed by value changes the ABI outside AVX code; the lane
// walk's helpers are always inlined into the rows that use them, so no such call exists.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace ibrac {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Homogeneous {
  double x, y, w;
};

// Narrows [lo, hi] to where a0 + t * a1 >= 0.
inline void clip_linear(double a0, double a1, double* lo, double* hi) {
  if (a1 > 0) {
    *lo = std::max(*lo, -a0 / a1);
  } else if (a1 < 0) {
    *hi = std::min(*hi, -a0 / a1);
  } else if (a0 < 0) {
    *lo = kInf;  // never satisfied
  }
}

// clamp(floor(v), 0, n - 1), without a libm call: for v in [0, n - 1) truncation is floor.
inline int clamp_index(double v, int n) {
  if (!(v >= 0)) return 0;  // also NaN
  if (v >= n - 1) return n - 1;
  return static_cast<int>(v);
}

// floor and ceil as the fast path computes them, without a libm call (the build targets plain
// x86-64, which has no rounding instruction): the same values, signed zeros included (copysign
// gives floor(-0.0) = -0.0 and keeps +0 for [0, 1)); libm beyond 2^52, where every double is an
// integer, and for inf and NaN. kInline false is std::floor and std::ceil: the plain walk's, and
// the fast path's where they are one instruction (the AVX2 rows, WebAssembly's f64.floor).
template <bool kInline>
inline double floor_of(double x) {
  if constexpr (kInline) {
    if (std::fabs(x) < 0x1p52) {
      const double t = static_cast<double>(static_cast<int64_t>(x));
      return std::copysign(t > x ? t - 1.0 : t, x);
    }
  }
  return std::floor(x);
}
template <bool kInline>
inline double ceil_of(double x) {
  if constexpr (kInline) return -floor_of<true>(-x);
  return std::ceil(x);
}

inline bool depths_agree(double a, double b, double tolerance) {
  return std::fabs(a - b) <= tolerance * std::max(a, b);
}

// Section 6.6: bilinear interpolation of the reference color at (u, v) over the neighbours whose
// inverse depth agrees with the crossing's surface; the nearer sample's pixel when none does.
template <bool kFast>
Rgb8 interpolate_color(const Reference& ref, double u, double v, double surface_inv,
                       double tolerance, int fallback_index) {
  const int w = ref.color.width, h = ref.color.height;
  const double fx = u - 0.5, fy = v - 0.5;
  const double x0f = floor_of<kFast>(fx), y0f = floor_of<kFast>(fy);
  const double ax = fx - x0f, ay = fy - y0f;
  const int x0 = static_cast<int>(x0f), y0 = static_cast<int>(y0f);
  double sum_r = 0, sum_g = 0, sum_b = 0, sum_w = 0;
  auto add = [&](size_t q, double wt) {
    if (!depths_agree(ref.inv_depth[q], surface_inv, tolerance)) return;
    const Rgb8 c = ref.color.pixels[q];
    sum_r += wt * c.r;
    sum_g += wt * c.g;
    sum_b += wt * c.b;
    sum_w += wt;
  };
  if (x0 >= 0 && x0 < w - 1 && y0 >= 0 && y0 < h - 1) {
    // All four neighbours inside (most crossings): the loop below without its bounds checks,
    // the same neighbours in the same order with the same weights.
    const size_t q = static_cast<size_t>(y0) * w + x0;
    const double wy0 = 1.0 - ay, wx0 = 1.0 - ax;
    add(q, wx0 * wy0);
    add(q + 1, ax * wy0);
    add(q + w, wx0 * ay);
    add(q + w + 1, ax * ay);
  } else {
    for (int j = 0; j < 2; ++j) {
      const int yy = y0 + j;
      if (yy < 0 || yy >= h) continue;
      const double wy = j ? ay : 1.0 - ay;
      for (int i = 0; i < 2; ++i) {
        const int xx = x0 + i;
        if (xx < 0 || xx >= w) continue;
        const double wx = i ? ax : 1.0 - ax;
        add(static_cast<size_t>(yy) * w + xx, wx * wy);
      }
    }
  }
  if (!(sum_w > 0)) return ref.color.pixels[static_cast<size_t>(fallback_index)];
  auto to8 = [&](double s) {
    const double v8 = floor_of<kFast>(s / sum_w + 0.5);
    return static_cast<uint8_t>(std::clamp(v8, 0.0, 255.0));
  };
  return {to8(sum_r), to8(sum_g), to8(sum_b)};
}

// The projected segment A -> B of one ray (6.3) and its samples (6.4): sample 0 is A, samples
// 1..interior are the pixel centers of the major axis strictly between A and B, and sample
// interior + 1 is B. Inverse depth r is affine in the screen parameter s in [0, 1].
struct Segment {
  double ta, tb, t1;
  double wa, wb;
  double ua, va, ub, vb, du, dv, ra, rb;
  double major_a, major_d, first_center, step;
  int64_t interior;
  int rw, rh;
  bool x_major;

  struct Sample {
    double s, r;
    int index;  // reference pixel
  };

  Sample sample(int64_t k) const {
    double s, u, v, r;
    if (k == 0) {
      s = 0.0, u = ua, v = va, r = ra;
    } else if (k > interior) {
      s = 1.0, u = ub, v = vb, r = rb;
    } else {
      const double center = first_center + static_cast<double>(k - 1) * step;
      s = (center - major_a) / major_d;
      u = ua + s * du;
      v = va + s * dv;
      r = ra + s * (rb - ra);
    }
    return {s, r, clamp_index(v, rh) * rw + clamp_index(u, rw)};
  }
};

// Number of half-integer centers c1 + j * step (j >= 0) strictly before `b`: an estimate, then
// corrected with the exact comparison so that every traversal sees the same count.
template <bool kFast>
int64_t count_centers(double c1, double step, double b) {
  auto before = [&](int64_t j) {
    const double c = c1 + static_cast<double>(j) * step;
    return step > 0 ? c < b : c > b;
  };
  const double est = (b - c1) * step;
  int64_t m = est > 0 ? static_cast<int64_t>(ceil_of<kFast>(est)) : 0;
  while (m > 0 && !before(m - 1)) --m;
  while (before(m)) ++m;
  return m;
}

// What every pixel of one frame shares: the new camera's center in the reference's homogeneous
// coordinates (6.2) and the near limit w_min. Computed once per frame, with the same operations
// a per-pixel computation would do.
struct FrameConstants {
  Homogeneous h0;
  double w_min;
  double near_a0, right_a0, bottom_a0;  // the constant terms of three of 6.2's constraints
  bool same_camera;
  Vec3 origin;
  FrameConstants(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                 const Camera& camera)
      : origin(camera.position) {
    same_camera = camera == ref.camera;
    const Vec3 c = camera.position - proj.position;
    h0 = {dot(c, proj.row_x), dot(c, proj.row_y), dot(c, proj.row_w)};
    w_min = 1e-9 * length(p.bounds.hi - p.bounds.lo);
    near_a0 = h0.w - w_min;
    right_a0 = ref.color.width * h0.w - h0.x;
    bottom_a0 = ref.color.height * h0.w - h0.y;
  }
};

// 6.3 from du and dv on: the major axis and the samples' centers. Shared by setup_segment and
// the lanes of segment_lanes.h, which compute everything before it.
template <bool kFast>
[[gnu::always_inline]] inline void finish_segment(Segment* g) {
  const bool x_major = std::fabs(g->du) >= std::fabs(g->dv);
  g->x_major = x_major;
  g->major_a = x_major ? g->ua : g->va;
  g->major_d = x_major ? g->du : g->dv;
  g->interior = 0;
  g->step = g->major_d > 0 ? 1.0 : -1.0;
  g->first_center = 0;
  if (g->major_d != 0) {
    g->first_center = g->major_d > 0 ? floor_of<kFast>(g->major_a + 0.5) + 0.5
                                     : ceil_of<kFast>(g->major_a - 0.5) - 0.5;
    g->interior = count_centers<kFast>(g->first_center, g->step, g->major_a + g->major_d);
  }
}

// 6.1 and 6.2: clips the ray `d` from the new camera's center to the bounds and to the
// reference view. Returns false with `res` final when no walk is needed.
template <bool kFast>
[[gnu::always_inline]] inline bool setup_segment(const Reference& ref,
                                                 const ReferenceProjection& proj,
                                                 const WalkParams& p, const FrameConstants& fc,
                                                 const Vec3& d, Segment* g, WalkResult* res) {
  res->color = p.background;
  const int rw = ref.color.width, rh = ref.color.height;
  double t0, t1;
  if (!clip_ray_to_box(p.bounds, fc.origin, d, 0.0, kInf, &t0, &t1)) return false;

  const Homogeneous& h0 = fc.h0;
  const Homogeneous h1{dot(d, proj.row_x), dot(d, proj.row_y), dot(d, proj.row_w)};
  double ta = t0, tb = t1;
  clip_linear(fc.near_a0, h1.w, &ta, &tb);
  clip_linear(h0.x, h1.x, &ta, &tb);
  clip_linear(fc.right_a0, rw * h1.w - h1.x, &ta, &tb);
  clip_linear(h0.y, h1.y, &ta, &tb);
  clip_linear(fc.bottom_a0, rh * h1.w - h1.y, &ta, &tb);
  if (!(ta <= tb) || ta > t0) {
    res->cls = PixelClass::kPossibleHit;
    res->reason = PossibleReason::kUnseenStart;
    return false;
  }

  g->ta = ta;
  g->tb = tb;
  g->t1 = t1;
  g->rw = rw;
  g->rh = rh;
  g->wa = h0.w + ta * h1.w;
  g->wb = h0.w + tb * h1.w;
  g->ua = (h0.x + ta * h1.x) / g->wa;
  g->va = (h0.y + ta * h1.y) / g->wa;
  g->ub = (h0.x + tb * h1.x) / g->wb;
  g->vb = (h0.y + tb * h1.y) / g->wb;
  g->ra = 1.0 / g->wa;
  g->rb = 1.0 / g->wb;
  g->du = g->ub - g->ua;
  g->dv = g->vb - g->va;
  finish_segment<kFast>(g);
  return true;
}

// 6.5: the crossing between samples `a` (in front) and `b` (behind).
template <bool kFast>
[[gnu::always_inline]] inline void finish_crossing(const Reference& ref, const WalkParams& p,
                                                   const Segment& g, const Segment::Sample& a,
                                                   double inv_a, const Segment::Sample& b,
                                                   double inv_b, WalkResult* res) {
  const double front = a.r - inv_a;   // >= 0
  const double behind = b.r - inv_b;  // < 0
  const double alpha = front / (front - behind);
  const double sc = a.s + alpha * (b.s - a.s);
  const double uc = g.ua + sc * g.du, vc = g.va + sc * g.dv;
  const double surface_inv = inv_a + alpha * (inv_b - inv_a);
  const double lambda = sc * g.wa / (sc * g.wa + (1.0 - sc) * g.wb);
  res->has_estimate = true;
  res->depth = g.ta + lambda * (g.tb - g.ta);
  res->color = interpolate_color<kFast>(ref, uc, vc, surface_inv, p.tolerance,
                                        alpha < 0.5 ? a.index : b.index);
  if (depths_agree(inv_a, inv_b, p.tolerance)) {
    res->cls = PixelClass::kDefiniteHit;
  } else {
    res->cls = PixelClass::kPossibleHit;
    res->reason = PossibleReason::kDepthJump;
  }
}

// Largest reference inverse depth over pixel columns [x0, x1] and rows [y0, y1] (inclusive), an
// upper bound read from the coarsest pyramid level that covers the box with 2x2 blocks.
double max_inv_over(const Reference& ref, int x0, int x1, int y0, int y1) {
  const int span = std::max(x1 - x0, y1 - y0) + 1;
  // The smallest level whose 2x2 blocks cover the span, at most the coarsest.
  const int level =
      std::min(kMaxInvLevels - 1,
               std::max(0, static_cast<int>(std::bit_width(static_cast<unsigned>(span - 1))) - 1));
  const int shift = level + 1;
  const int bx0 = x0 >> shift, bx1 = x1 >> shift, by0 = y0 >> shift, by1 = y1 >> shift;
  const std::vector<double>& m = ref.max_inv[static_cast<size_t>(level)];
  const int mw = ref.max_inv_width[static_cast<size_t>(level)];
  double best = 0;
  for (int by = by0; by <= by1; ++by) {
    const double* row = m.data() + static_cast<size_t>(by) * mw;
    for (int bx = bx0; bx <= bx1; ++bx) best = std::max(best, row[bx]);
  }
  return best;
}

// 6.4, end: in front all the way. A definite miss needs the ray to leave the bounds inside the
// reference image and clearly in front of what the last sample's pixel shows: the last sample is
// an exact point, the reference a pixel-center sample, and on a surface seen at a grazing angle
// the two differ by more than the ray's distance to it.
void finish_in_front(const WalkParams& p, const Segment& g, double last_r, double last_inv,
                     bool translucent, WalkResult* res) {
  if (g.tb < g.t1) {
    res->cls = PixelClass::kPossibleHit;
    res->reason = PossibleReason::kLeftReference;
  } else if (last_inv > 0 && depths_agree(last_r, last_inv, p.tolerance)) {
    res->cls = PixelClass::kPossibleHit;
    res->reason = PossibleReason::kGrazingExit;
  } else if (translucent) {
    // It passed over something the reference saw but could not place in depth.
    res->cls = PixelClass::kPossibleHit;
    res->reason = PossibleReason::kTranslucent;
  }
}

[[gnu::always_inline]] inline void walk_samples(const Reference& ref, const WalkParams& p,
                                                const Segment& g, Traversal traversal,
                                                WalkResult* out);

}  // namespace

namespace {

WalkResult walk(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                const FrameConstants& fc, const Camera& camera, int x, int y, Traversal traversal) {
  WalkResult res;
  // 6.0: the reference's own camera sees the reference.
  if (fc.same_camera) {
    const size_t i = static_cast<size_t>(y) * camera.width + x;
    res.color = ref.color.pixels[i];
    if (ref.depth_code[i] != 0 || ref.translucent[i]) {
      res.cls = PixelClass::kDefiniteHit;
      res.has_estimate = true;
      res.depth = ref.inv_depth[i] > 0 ? 1.0 / ref.inv_depth[i] : kInf;
    }
    return res;
  }
  Segment g;
  if (!setup_segment<false>(ref, proj, p, fc, camera.pixel_ray(x, y), &g, &res)) return res;
  walk_samples(ref, p, g, traversal, &res);
  return res;
}

// 6.4 after the segment's set-up, the plain walk or the pyramid's skips over exact samples.
[[gnu::always_inline]] inline void walk_samples(const Reference& ref, const WalkParams& p,
                                                const Segment& g, Traversal traversal,
                                                WalkResult* out) {
  WalkResult& res = *out;
  // 6.4: the first sample must be in front.
  Segment::Sample prev = g.sample(0);
  double prev_inv = ref.inv_depth[static_cast<size_t>(prev.index)];
  bool translucent = ref.translucent[static_cast<size_t>(prev.index)];
  if (prev.r < prev_inv) {
    res.cls = PixelClass::kPossibleHit;
    res.reason = PossibleReason::kBehindAtStart;
    return;
  }
  const int64_t last = g.interior + 1;
  int64_t k = 1;
  int64_t run = 16;      // hierarchical: how many samples to try to skip at once
  int64_t next_try = 1;  // and the first sample to try at
  while (k <= last) {
    if (traversal == Traversal::kHierarchical && k >= next_try && last - k >= 8) {
      // Samples k .. k2 are all in front if the ray's nearest-to-far inverse depth over them
      // (r is monotone along the segment) is at least the largest reference inverse depth of
      // every pixel they can touch (pixel coordinates are monotone too).
      const int64_t k2 = std::min(last, k + run - 1);
      const Segment::Sample sa = g.sample(k), sb = g.sample(k2);
      const int xa = sa.index % g.rw, xb = sb.index % g.rw;
      const int ya = sa.index / g.rw, yb = sb.index / g.rw;
      const double bound =
          max_inv_over(ref, std::min(xa, xb), std::max(xa, xb), std::min(ya, yb), std::max(ya, yb));
      if (std::min(sa.r, sb.r) >= bound) {
        prev = sb;
        prev_inv = ref.inv_depth[static_cast<size_t>(sb.index)];
        k = k2 + 1;
        run = std::min<int64_t>(run * 2, 64);
        continue;
      }
      // Something is near: walk the next stretch plainly before trying again.
      run = std::max<int64_t>(run / 2, 8);
      next_try = k + run;
    }
    const Segment::Sample cur = g.sample(k);
    const double inv = ref.inv_depth[static_cast<size_t>(cur.index)];
    translucent = translucent || ref.translucent[static_cast<size_t>(cur.index)];
    if (cur.r < inv) {
      finish_crossing<false>(ref, p, g, prev, prev_inv, cur, inv, &res);
      return;
    }
    prev = cur;
    prev_inv = inv;
    ++k;
  }
  finish_in_front(p, g, prev.r, prev_inv, translucent, &res);
}

// The fast walk's interior samples (1 .. interior): the same values as Segment::sample, from the
// same operations, without its branches on k, with rb - ra computed once (the same rounded
// difference), and with clamps that need no branch for NaN (every input is finite: checked per
// segment). The major axis's pixel comes from the center c itself: the exact major coordinate
// a + s * D, s = (c - a) / D, is within a few units of 2^-53 * (|a| + |D|) of c (|c - a| is at
// most |D| plus the rounding of a + D, and |D| >= 1e-6, |a| + |D| < 1e9 are checked), far less
// than the 0.5 that separates the half-integer c from the pixel edges, so floor and clamp agree.
struct FastSample {
  double s, r;
  int major, minor;  // pixel coordinates on the major and minor axis
};

struct InteriorSamples {
  double first_center, step, major_a, major_d, minor_a, minor_d, ra, dr;
  double major_max, minor_max;  // last pixel on each axis

  explicit InteriorSamples(const Segment& g)
      : first_center(g.first_center),
        step(g.step),
        major_a(g.major_a),
        major_d(g.major_d),
        minor_a(g.x_major ? g.va : g.ua),
        minor_d(g.x_major ? g.dv : g.du),
        ra(g.ra),
        dr(g.rb - g.ra),
        major_max(g.x_major ? g.rw - 1 : g.rh - 1),
        minor_max(g.x_major ? g.rh - 1 : g.rw - 1) {}

  static bool applies(const Segment& g) {
    const double reach = std::fabs(g.major_a) + std::fabs(g.major_d);
    // The six end-point values all finite, with one comparison: x - x is +0 for a finite x and
    // NaN for an infinite or NaN one, so the sum is 0 exactly when every x is finite (the build
    // keeps IEEE semantics: no -ffast-math folds x - x).
    const double finite = ((g.ua - g.ua) + (g.va - g.va)) + ((g.ub - g.ub) + (g.vb - g.vb)) +
                          ((g.ra - g.ra) + (g.rb - g.rb));
    return finite == 0 && std::fabs(g.major_d) >= 1e-6 && reach < 1e9;
  }

  // clamp_index for a finite v.
  static int clamp_finite(double v, double max) {
    return static_cast<int>(std::min(std::max(v, 0.0), max));
  }
  // The same, truncated first and clamped as an integer (no branch): for v in (-1, 0) both give
  // 0, below both give 0, at or past max both give max. The walk's coordinates are never NaN
  // and far inside int's range: the major one is a center below 1e9, the minor one lies in the
  // reference image, where 6.2's view constraints clip the segment.
  static int clamp_major(double v, int max) {
    const int t = static_cast<int>(v);  // |v| < 2^31: a center below 1e9, a pixel of the image
    return t < 0 ? 0 : (t > max ? max : t);
  }

  FastSample at(int64_t k) const {
    const double center = first_center + static_cast<double>(k - 1) * step;
    const double s = (center - major_a) / major_d;
    const double minor = minor_a + s * minor_d;
    const double r = ra + s * dr;
    return {s, r, clamp_finite(center, major_max), clamp_finite(minor, minor_max)};
  }
};

// 6.4 as walk_samples' hierarchical traversal, on the interior samples above, reusing the
// samples a failed skip computed, and with pixel coordinates kept apart (no division by the
// width to recover them). kInlineFloor as floor_of's.
//
// Between two skip attempts the samples are walked in a loop of their own: the center stepped by
// +-1 (exact: half-integers far below 2^52, so c1 + (k - 1) * step and the running sum are the
// same double), the pixel index from two strides instead of a branch on the major axis, and the
// translucent flags or-ed without a branch. Which runs are tried does not change a result: a
// skip only passes over samples the pyramid proves in front and free of translucent pixels, and
// leaves `prev` at the sample the plain walk would hold there (tested against walk_pixel).
template <bool kInlineFloor>
void walk_samples_fast(const Reference& ref, const WalkParams& p, const Segment& g,
                       WalkResult* res) {
  const InteriorSamples in(g);
  const double* inv_depth = ref.inv_depth.data();
  const uint8_t* translucent_at = ref.translucent.data();
  const int rw = g.rw;
  const int major_stride = g.x_major ? 1 : rw, minor_stride = g.x_major ? rw : 1;
  auto index_of = [&](const FastSample& f) {
    return f.major * major_stride + f.minor * minor_stride;
  };
  const int64_t last = g.interior + 1;
  // B (k = last) and A (k = 0) as Segment::sample computes them, clamped without branches: every
  // input is finite here, and for a finite v clamp_finite is clamp_index.
  const double rw_max = g.rw - 1, rh_max = g.rh - 1;
  const int bx = InteriorSamples::clamp_finite(g.ub, rw_max),
            by = InteriorSamples::clamp_finite(g.vb, rh_max);
  const FastSample end{1.0, g.rb, g.x_major ? bx : by, g.x_major ? by : bx};
  auto sample = [&](int64_t k) -> FastSample { return k < last ? in.at(k) : end; };

  const Segment::Sample first{0.0, g.ra,
                              InteriorSamples::clamp_finite(g.va, rh_max) * rw +
                                  InteriorSamples::clamp_finite(g.ua, rw_max)};
  Segment::Sample prev = first;
  double prev_inv = inv_depth[first.index];
  uint8_t translucent = translucent_at[first.index];
  if (first.r < prev_inv) {
    res->cls = PixelClass::kPossibleHit;
    res->reason = PossibleReason::kBehindAtStart;
    return;
  }
  int64_t k = 1;
  int64_t run = 16, next_try = 1;
  // First a segment of up to 32 samples whole: most walks at small steps are short and in front
  // all the way (brainsmall's orbit: 72% of them, half over 9 samples or fewer, which the runs
  // below never try), and one look-up settles those. When it fails, 8 samples are walked before
  // trying again. (Whole segments up to 9, 16, 32 and 64 samples measured: 32 fewest
  // instructions, docs/results.md.)
  bool whole = last >= 4 && last <= 32;
  while (k <= last) {
    if (whole || (k >= next_try && last - k >= 8)) {
      const int64_t k2 = whole ? last : std::min(last, k + run - 1);
      const FastSample a = in.at(k), b = sample(k2);
      const int major0 = std::min(a.major, b.major), major1 = std::max(a.major, b.major);
      const int minor0 = std::min(a.minor, b.minor), minor1 = std::max(a.minor, b.minor);
      const double bound = g.x_major ? max_inv_over(ref, major0, major1, minor0, minor1)
                                     : max_inv_over(ref, minor0, minor1, major0, major1);
      if (std::min(a.r, b.r) >= bound) {
        prev = {b.s, b.r, index_of(b)};
        prev_inv = inv_depth[prev.index];
        k = k2 + 1;
        run = std::min<int64_t>(run * 2, 64);
        continue;
      }
      whole = false;
      run = std::max<int64_t>(run / 2, 8);
      next_try = k + run;
    }
    // Plain samples up to the next attempt, or to B when no attempt is left. The loop carries
    // only the center: the sample before the one that stops it is computed again afterwards (the
    // same operations, the same values).
    const int64_t stop = next_try > k && next_try <= last - 8 ? next_try : last + 1;
    const int64_t interior_stop = std::min(stop, last);
    const int64_t k0 = k;
    double center = in.first_center + static_cast<double>(k - 1) * in.step;
    const int major_last = static_cast<int>(in.major_max),
              minor_last = static_cast<int>(in.minor_max);
    bool crossed = false;
    double s = 0, r = 0, inv = 0;
    int index = 0;
    for (; k < interior_stop; ++k, center += in.step) {
      s = (center - in.major_a) / in.major_d;
      r = in.ra + s * in.dr;
      index = InteriorSamples::clamp_major(center, major_last) * major_stride +
              InteriorSamples::clamp_major(in.minor_a + s * in.minor_d, minor_last) * minor_stride;
      inv = inv_depth[index];
      translucent |= translucent_at[index];
      if (r < inv) {
        crossed = true;
        break;
      }
    }
    if (k > k0) {
      // The last sample the loop passed in front of (before the loop: prev as it was).
      const FastSample f = in.at(k - 1);
      prev = {f.s, f.r, index_of(f)};
      prev_inv = inv_depth[prev.index];
    }
    if (crossed) {
      finish_crossing<kInlineFloor>(ref, p, g, prev, prev_inv, {s, r, index}, inv, res);
      return;
    }
    if (k == last && stop > last) {
      const int end_index = index_of(end);
      const double end_inv = inv_depth[end_index];
      translucent |= translucent_at[end_index];
      if (end.r < end_inv) {
        finish_crossing<kInlineFloor>(ref, p, g, prev, prev_inv, {end.s, end.r, end_index}, end_inv,
                                      res);
        return;
      }
      prev = {end.s, end.r, end_index};
      prev_inv = end_inv;
      ++k;
    }
  }
  finish_in_front(p, g, prev.r, prev_inv, translucent != 0, res);
}

// The new camera's rays, as Camera::pixel_ray computes them: (forward + right * a) + up * b,
// with a per column and b per row, each computed once per frame. The columns are kept per
// component (for the lanes' loads) and padded with copies of the last one to whole chunks.
struct FrameRays {
  std::vector<double> cx, cy, cz;  // forward + right * a
  std::vector<Vec3> row;           // up * b
  explicit FrameRays(const Camera& c) {
    const size_t padded = (static_cast<size_t>(c.width) + kLaneChunk - 1) / kLaneChunk * kLaneChunk;
    cx.resize(padded);
    cy.resize(padded);
    cz.resize(padded);
    row.resize(static_cast<size_t>(c.height));
    for (size_t x = 0; x < padded; ++x) {
      const int col = std::min(static_cast<int>(x), c.width - 1);
      const double a = ((col + 0.5) - 0.5 * c.width) / c.focal;
      const Vec3 v = c.forward + c.right * a;
      cx[x] = v.x;
      cy[x] = v.y;
      cz[x] = v.z;
    }
    for (int y = 0; y < c.height; ++y) {
      const double b = (0.5 * c.height - (y + 0.5)) / c.focal;
      row[static_cast<size_t>(y)] = c.up * b;
    }
  }
};

// segment_lanes.h's view of FrameConstants.
SegmentConstants segment_constants(const Reference& ref, const ReferenceProjection& proj,
                                   const WalkParams& p, const FrameConstants& fc) {
  SegmentConstants c;
  for (int axis = 0; axis < 3; ++axis) {
    const double o = fc.origin[axis], lo = p.bounds.lo[axis], hi = p.bounds.hi[axis];
    c.slab_lo[axis] = lo - o;
    c.slab_hi[axis] = hi - o;
    c.outside[axis] = o < lo || o > hi;
  }
  c.row_x = proj.row_x;
  c.row_y = proj.row_y;
  c.row_w = proj.row_w;
  c.h0x = fc.h0.x;
  c.h0y = fc.h0.y;
  c.h0w = fc.h0.w;
  c.near_a0 = fc.near_a0;
  c.right_a0 = fc.right_a0;
  c.bottom_a0 = fc.bottom_a0;
  c.width = ref.color.width;
  c.height = ref.color.height;
  return c;
}

// 6.4-6.6 on the fast path.
template <bool kInlineFloor>
void walk_segment(const Reference& ref, const WalkParams& p, const Segment& g, WalkResult* res) {
  if (InteriorSamples::applies(g))
    walk_samples_fast<kInlineFloor>(ref, p, g, res);
  else
    walk_samples(ref, p, g, Traversal::kHierarchical, res);
}

// The walk of lane `k` after the lanes' set-up: the rest of 6.3 and 6.4-6.6 on the fast
// path.
template <bool kInlineFloor>
WalkResult walk_lane(const Reference& ref, const WalkParams& p, const SegmentLanes& l, int k) {
  WalkResult res;
  res.color = p.background;
  if (l.state_of(k) == LaneState::kMissesBounds) return res;
  if (l.state_of(k) == LaneState::kUnseenStart) {
    res.cls = PixelClass::kPossibleHit;
    res.reason = PossibleReason::kUnseenStart;
    return res;
  }
  Segment g;
  g.ta = l.ta[k];
  g.tb = l.tb[k];
  g.t1 = l.t1[k];
  g.rw = ref.color.width;
  g.rh = ref.color.height;
  g.wa = l.wa[k];
  g.wb = l.wb[k];
  g.ua = l.ua[k];
  g.va = l.va[k];
  g.ub = l.ub[k];
  g.vb = l.vb[k];
  g.ra = l.ra[k];
  g.rb = l.rb[k];
  g.du = l.du[k];
  g.dv = l.dv[k];
  finish_segment<kInlineFloor>(&g);
  walk_segment<kInlineFloor>(ref, p, g, &res);
  return res;
}

// The fast path with the scalar set-up of each pixel (SegmentKernel::kScalar).
template <bool kInlineFloor>
WalkResult walk_scalar(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                       const FrameConstants& fc, const Vec3& d) {
  WalkResult res;
  Segment g;
  if (setup_segment<kInlineFloor>(ref, proj, p, fc, d, &g, &res))
    walk_segment<kInlineFloor>(ref, p, g, &res);
  return res;
}

void store(const WalkResult& r, size_t i, Extraction* out) {
  out->cls[i] = r.cls;
  out->reason[i] = r.reason;
  out->color.pixels[i] = r.color;
  out->has_estimate[i] = r.has_estimate ? 1 : 0;
  out->depth[i] = r.has_estimate ? r.depth : kInf;
}

// What the fast path's rows share.
struct FastFrame {
  const Reference& ref;
  const WalkParams& params;
  const ReferenceProjection& proj;
  const FrameConstants& fc;
  const FrameRays& rays;
  const SegmentConstants& sc;
  SegmentKernel kernel;
  Extraction* out;
};

// R_I in lanes (kVec4: the AVX2 rows; kVec4Generic: the same code for the baseline instruction
// set, which is WebAssembly SIMD128's kernel): the rest of 6.3 (finish_segment, InteriorSamples'
// constants and applies, A's and B's pixels, the whole-segment try's box) for a whole chunk four
// pixels at a time, then 6.4's interior samples of four pixels of the chunk in lockstep, a lane
// that finishes its walk refilled at once with the chunk's next walking pixel (neighbours' walks
// differ in length: docs/results.md, "R_I in lanes"). Every lane does the scalar fast walk's IEEE
// operations in its order (branches as selects on the same comparisons); what is left per pixel
// (the first sample's test, the pyramid's look-up, the crossing, the end of 6.4) is the scalar
// code's. Which walks run in lanes changes no result (tested against walk_pixel(kPlain) with
// every kernel, epipolar_walk_test.cpp).
namespace lanes {

using V4 = double __attribute__((vector_size(32)));
using M4 = int64_t __attribute__((vector_size(32)));  // all ones where true
using I4 = int32_t __attribute__((vector_size(16)));

template <class V, class T>
[[gnu::always_inline]] inline V vload(const T* p) {
  V v;
  std::memcpy(&v, p, sizeof(V));
  return v;
}
template <class V, class T>
[[gnu::always_inline]] inline void vstore(T* p, V v) {
  std::memcpy(p, &v, sizeof(V));
}
[[gnu::always_inline]] inline V4 vsplat(double s) {
  return V4{s, s, s, s};
}
[[gnu::always_inline]] inline V4 vselect(M4 m, V4 a, V4 b) {
  return (V4)((m & (M4)a) | (~m & (M4)b));
}
// std::fabs: the sign bit cleared.
[[gnu::always_inline]] inline V4 vabs(V4 v) {
  return (V4)((M4)v & std::numeric_limits<int64_t>::max());
}
// The two halves or-ed first: one vector or and two extractions instead of four.
[[gnu::always_inline]] inline bool any_lane(M4 m) {
  using M2 = int64_t __attribute__((vector_size(16)));
  M2 lo, hi;
  std::memcpy(&lo, &m, sizeof(M2));
  std::memcpy(&hi, reinterpret_cast<const char*>(&m) + sizeof(M2), sizeof(M2));
  const M2 both = lo | hi;
  return (both[0] | both[1]) != 0;
}

// finish_segment and InteriorSamples for every pixel of a chunk; the lanes of `fast` are those
// that walk and that InteriorSamples::applies to, the others take walk_lane.
struct ChunkSegments {
  alignas(64) double major_a[kLaneChunk], major_d[kLaneChunk];
  alignas(64) double minor_a[kLaneChunk], minor_d[kLaneChunk];
  alignas(64) double first_center[kLaneChunk], step[kLaneChunk], dr[kLaneChunk];
  alignas(64) double interior[kLaneChunk];  // count_centers' result, exact in a double
  alignas(64) int64_t x_major[kLaneChunk];  // all ones where |du| >= |dv|
  alignas(64) int64_t fast[kLaneChunk];
  // A fast lane's first sample A and last sample B (their reference pixels), and the pyramid's
  // box over sample 1 and B with sample 1's r: the whole-segment try's inputs.
  alignas(64) int32_t first_index[kLaneChunk], end_index[kLaneChunk];
  alignas(64) int32_t box_x0[kLaneChunk], box_x1[kLaneChunk], box_y0[kLaneChunk],
      box_y1[kLaneChunk];
  alignas(64) double r1[kLaneChunk];
  uint64_t walking, unseen;  // bit k: pixel k of the chunk walks, starts unseen (6.2)
  // A chunk of misses' colours and depths, copied as a block (a fill of 3-byte pixels and of
  // doubles is a loop of single stores).
  Rgb8 background[kLaneChunk];
  double infinity[kLaneChunk];
};
static_assert(kLaneChunk <= 64, "a chunk's pixels are the bits of a uint64_t");

// floor and ceil of |x| < 2^51 without a rounding instruction (the vector extensions have none):
// (x + 1.5 * 2^52) - 1.5 * 2^52 is the integer nearest to x (the sum lies in [2^52, 2^53), where
// the doubles are the integers), and floor is it, or it minus 1 where it is above x. The same
// values as std::floor and std::ceil but for the sign of a zero result (+0 where those give
// -0.0), which no use below sees: a first center adds or subtracts 0.5 to it, and a count is
// taken only where it is at least 1. Every fast lane's value is below 2e9 + 1 (applies' reach).
[[gnu::always_inline]] inline V4 nearest_lanes(V4 x) {
  const V4 big = vsplat(0x1.8p52);
  return (x + big) - big;
}
[[gnu::always_inline]] inline V4 floor_lanes(V4 x) {
  const V4 n = nearest_lanes(x);
  return vselect(n > x, n - vsplat(1.0), n);
}
[[gnu::always_inline]] inline V4 ceil_lanes(V4 x) {
  const V4 n = nearest_lanes(x);
  return vselect(n < x, n + vsplat(1.0), n);
}

// How the lanes turn a double into an int32, for pixel coordinates far inside int's range (each
// use says why). kConvert: __builtin_convertvector, truncation (cvttpd2dq in the AVX2 rows).
// kFloorBits, the generic rows': floor(x) read from the bits of x + 1.5 * 2^52 with vector adds,
// a compare and a shuffle, exact for |x| < 2^51. Emscripten's Clang 14 splits a SIMD128
// conversion of doubles into one guarded scalar conversion per lane (a branch each) unless
// nontrapping-fptoint is on, and that changes every scalar conversion of the file (an
// out-of-range cast saturates instead of giving INT_MIN as x86-64 does); kFloorBits took 8% off
// bs20.ibrac's WebAssembly decode (docs/results.md, "R_I's lanes in WebAssembly SIMD128").
// Every use clamps the result to [0, max], where floor and truncation agree.
enum class ToInt { kConvert, kFloorBits };
template <ToInt kToInt>
[[gnu::always_inline]] inline I4 to_int_lanes(V4 x) {
  if constexpr (kToInt == ToInt::kConvert) {
    return __builtin_convertvector(x, I4);
  } else {
    const V4 big = vsplat(0x1.8p52);
    const V4 y = x + big;                      // 1.5 * 2^52 + n, n the integer nearest to x
    const M4 above = (y - big) > x;            // n > x: floor(x) is n - 1 (all ones is -1)
    const M4 bits = (M4)y + above;             // the low 32 bits: floor(x) in two's complement
    return __builtin_convertvector(bits, I4);  // int64 to int32 keeps the low 32 bits
  }
}

// InteriorSamples::clamp_finite, static_cast<int>(std::min(std::max(v, 0.0), max)), in lanes
// (std::max as `v < 0 ? 0 : v`, std::min as `max < v ? max : v`); a lane that is not fast is
// set to 0 first, so that no conversion sees a value outside int's range.
template <ToInt kToInt>
[[gnu::always_inline]] inline I4 clamp_finite_lanes(M4 fast, V4 v, V4 max) {
  const V4 zero = vsplat(0.0);
  v = vselect(fast, v, zero);
  v = vselect(v < zero, zero, v);
  v = vselect(max < v, max, v);
  return to_int_lanes<kToInt>(v);
}

template <ToInt kToInt>
[[gnu::always_inline]] inline void finish_segments(const SegmentLanes& l, int count, int rw, int rh,
                                                   ChunkSegments* cs) {
  const V4 zero = vsplat(0.0), one = vsplat(1.0), half = vsplat(0.5);
  const V4 rw_max = vsplat(rw - 1), rh_max = vsplat(rh - 1);
  const I4 width{rw, rw, rw, rw};
  cs->walking = 0;
  cs->unseen = 0;
  for (int i = 0; i < count; i += 4) {
    const M4 state = vload<M4>(l.state + i);
    // Only the walking lanes' outputs are read (kMissesBounds is 0).
    if (!any_lane(state)) continue;
    const M4 walking = state == static_cast<int64_t>(LaneState::kWalk);
    const M4 unseen = state == static_cast<int64_t>(LaneState::kUnseenStart);
    cs->walking |= static_cast<uint64_t>((walking[0] & 1) | (walking[1] & 2) | (walking[2] & 4) |
                                         (walking[3] & 8))
                   << i;
    cs->unseen |=
        static_cast<uint64_t>((unseen[0] & 1) | (unseen[1] & 2) | (unseen[2] & 4) | (unseen[3] & 8))
        << i;
    if (!any_lane(walking)) continue;
    const V4 ua = vload<V4>(l.ua + i), va = vload<V4>(l.va + i), ub = vload<V4>(l.ub + i),
             vb = vload<V4>(l.vb + i), ra = vload<V4>(l.ra + i), rb = vload<V4>(l.rb + i),
             du = vload<V4>(l.du + i), dv = vload<V4>(l.dv + i);
    // finish_segment: the major axis, its start and direction.
    const M4 x_major = vabs(du) >= vabs(dv);
    const V4 major_a = vselect(x_major, ua, va), major_d = vselect(x_major, du, dv);
    // InteriorSamples::applies, the same expressions.
    const V4 reach = vabs(major_a) + vabs(major_d);
    const V4 finite = ((ua - ua) + (va - va)) + ((ub - ub) + (vb - vb)) + ((ra - ra) + (rb - rb));
    const M4 fast =
        walking & (finite == zero) & (vabs(major_d) >= vsplat(1e-6)) & (reach < vsplat(1e9));
    const M4 forward = major_d > zero;
    const V4 step = vselect(forward, one, -one);
    // The first center (major_d is not 0 in a fast lane): floor(a + 0.5) + 0.5 forward,
    // ceil(a - 0.5) - 0.5 backward.
    const V4 up = major_a + half, down = major_a - half;
    const V4 first = vselect(forward, floor_lanes(up) + half, ceil_lanes(down) - half);
    // count_centers: the estimate, then its two corrections checked in every lane; a lane that
    // needs one (rare) counts again with the scalar code.
    const V4 b = major_a + major_d;
    const V4 est = (b - first) * step;
    const V4 m = vselect(est > zero, ceil_lanes(est), zero);
    auto before = [&](V4 c) -> M4 { return (forward & (c < b)) | (~forward & (c > b)); };
    const M4 fix =
        fast & (((m > zero) & ~before(first + (m - one) * step)) | before(first + m * step));
    vstore(cs->major_a + i, major_a);
    vstore(cs->major_d + i, major_d);
    vstore(cs->minor_a + i, vselect(x_major, va, ua));
    vstore(cs->minor_d + i, vselect(x_major, dv, du));
    vstore(cs->first_center + i, first);
    vstore(cs->step + i, step);
    vstore(cs->dr + i, rb - ra);
    vstore(cs->interior + i, m);
    vstore(cs->x_major + i, x_major);
    vstore(cs->fast + i, fast);
    // walk_samples_fast's A and B, and sample 1 (InteriorSamples::at(1)).
    const I4 ax = clamp_finite_lanes<kToInt>(fast, ua, rw_max),
             ay = clamp_finite_lanes<kToInt>(fast, va, rh_max);
    const I4 bx = clamp_finite_lanes<kToInt>(fast, ub, rw_max),
             by = clamp_finite_lanes<kToInt>(fast, vb, rh_max);
    vstore(cs->first_index + i, ay * width + ax);
    vstore(cs->end_index + i, by * width + bx);
    const V4 minor_a = vselect(x_major, va, ua), minor_d = vselect(x_major, dv, du);
    const V4 s1 = (first - major_a) / major_d;
    vstore(cs->r1 + i, ra + s1 * (rb - ra));
    const I4 major1 = clamp_finite_lanes<kToInt>(fast, first, vselect(x_major, rw_max, rh_max));
    const I4 minor1 =
        clamp_finite_lanes<kToInt>(fast, minor_a + s1 * minor_d, vselect(x_major, rh_max, rw_max));
    const I4 xm = __builtin_convertvector(x_major, I4);  // all ones or 0, per lane
    const I4 x1 = (xm & major1) | (~xm & minor1), y1 = (xm & minor1) | (~xm & major1);
    vstore(cs->box_x0 + i, x1 < bx ? x1 : bx);
    vstore(cs->box_x1 + i, x1 < bx ? bx : x1);
    vstore(cs->box_y0 + i, y1 < by ? y1 : by);
    vstore(cs->box_y1 + i, y1 < by ? by : y1);
    if (any_lane(fix))
      for (int j = 0; j < 4; ++j)
        if (fix[j])
          cs->interior[i + j] = static_cast<double>(count_centers<false>(first[j], step[j], b[j]));
  }
}

// store() over a pixel stored as a miss: the colour, the estimate's flag and the depth only where
// there is an estimate (otherwise they are the miss's: background, 0 and +inf).
[[gnu::always_inline]] inline void store_walk(const WalkResult& r, size_t i, Extraction* out) {
  out->cls[i] = r.cls;
  out->reason[i] = r.reason;
  if (r.has_estimate) {
    out->color.pixels[i] = r.color;
    out->has_estimate[i] = 1;
    out->depth[i] = r.depth;
  }
}

// The fields of a Segment that the crossing (6.5) and the end of 6.4 read.
inline Segment end_view(const SegmentLanes& l, int k) {
  Segment g;
  g.ta = l.ta[k];
  g.tb = l.tb[k];
  g.t1 = l.t1[k];
  g.wa = l.wa[k];
  g.wb = l.wb[k];
  g.ua = l.ua[k];
  g.va = l.va[k];
  g.du = l.du[k];
  g.dv = l.dv[k];
  return g;
}

// The four lanes' walks: per lane the interior sample it is at, its segment's constants and the
// last sample it passed in front of.
struct Lanes {
  alignas(32) double center[4], major_a[4], major_d[4], minor_a[4], minor_d[4], ra[4], dr[4];
  alignas(32) double step[4], k[4], last[4];
  alignas(32) double prev_s[4], prev_r[4], prev_inv[4];
  alignas(16) int32_t prev_index[4], major_max[4], minor_max[4], major_stride[4], minor_stride[4];
  alignas(16) int32_t translucent[4];
  int32_t pixel[4];
};

// The chunk's pixels whose walk goes to the lanes, in chunk order, with their first sample A.
struct Queue {
  int n = 0;
  int pixel[kLaneChunk], first_index[kLaneChunk];
  double first_inv[kLaneChunk];
  uint8_t translucent[kLaneChunk];
};

// Walks the chunk: each pixel's result stored into `out` at row_start + its position.
template <ToInt kToInt>
[[gnu::always_inline]] inline void walk_chunk(const FastFrame& f, const SegmentLanes& l, int count,
                                              size_t row_start, ChunkSegments* cs, Queue* q) {
  const Reference& ref = f.ref;
  const WalkParams& p = f.params;
  const double* inv_depth = ref.inv_depth.data();
  const uint8_t* translucent_at = ref.translucent.data();
  const int rw = ref.color.width, rh = ref.color.height;
  finish_segments<kToInt>(l, count, rw, rh, cs);
  // Every pixel first as a miss (6.1's outcome without a hit: what walk_lane returns for
  // kMissesBounds), then the unseen starts; the walks overwrite theirs.
  Extraction& out = *f.out;
  std::fill_n(out.cls.begin() + row_start, count, PixelClass::kDefiniteMiss);
  std::fill_n(out.reason.begin() + row_start, count, PossibleReason::kNone);
  std::copy_n(cs->background, count, out.color.pixels.begin() + row_start);
  std::fill_n(out.has_estimate.begin() + row_start, count, uint8_t{0});
  std::copy_n(cs->infinity, count, out.depth.begin() + row_start);
  const uint64_t in_chunk = count == 64 ? ~uint64_t{0} : (uint64_t{1} << count) - 1;
  for (uint64_t bits = cs->unseen & in_chunk; bits != 0; bits &= bits - 1) {
    const size_t i = row_start + static_cast<size_t>(std::countr_zero(bits));
    out.cls[i] = PixelClass::kPossibleHit;
    out.reason[i] = PossibleReason::kUnseenStart;
  }
  q->n = 0;
  for (uint64_t bits = cs->walking & in_chunk; bits != 0; bits &= bits - 1) {
    const int k = std::countr_zero(bits);
    const size_t out_index = row_start + static_cast<size_t>(k);
    WalkResult res;
    res.color = p.background;
    const int64_t last = static_cast<int64_t>(cs->interior[k]) + 1;
    if (!cs->fast[k]) {
      // Not a fast lane: the scalar walk, which checks what the lanes need (finite inputs).
      store(walk_lane<false>(ref, p, l, k), out_index, f.out);
      continue;
    }
    // walk_samples_fast up to its sample loop: A must be in front.
    const int first_index = cs->first_index[k];
    const double first_inv = inv_depth[first_index];
    const uint8_t first_translucent = translucent_at[first_index];
    if (l.ra[k] < first_inv) {
      res.cls = PixelClass::kPossibleHit;
      res.reason = PossibleReason::kBehindAtStart;
      store_walk(res, out_index, f.out);
      continue;
    }
    const int end_index = cs->end_index[k];
    const double end_r = l.rb[k];
    if (last >= 4) {
      // The whole segment against the pyramid: sample 1 and B. Walks of every length try it
      // (the scalar walk only up to 32 samples): in lanes a failed try costs one look-up, a walk
      // in front all the way skips every sample (bs20.ibrac's 20 frames 1,971.7 M instructions
      // with the scalar walk's limit, 1,956.4 M without; builtin:volume at 30 degrees 265.0 M
      // and 230.0 M).
      const double bound =
          max_inv_over(ref, cs->box_x0[k], cs->box_x1[k], cs->box_y0[k], cs->box_y1[k]);
      if (std::min(cs->r1[k], end_r) >= bound) {
        finish_in_front(p, end_view(l, k), end_r, inv_depth[end_index], first_translucent != 0,
                        &res);
        store_walk(res, out_index, f.out);
        continue;
      }
    } else if (last == 1) {
      // No interior sample: B after A.
      const double end_inv = inv_depth[end_index];
      const Segment g = end_view(l, k);
      if (end_r < end_inv)
        finish_crossing<false>(ref, p, g, {0.0, l.ra[k], first_index}, first_inv,
                               {1.0, end_r, end_index}, end_inv, &res);
      else
        finish_in_front(p, g, end_r, end_inv, (first_translucent | translucent_at[end_index]) != 0,
                        &res);
      store_walk(res, out_index, f.out);
      continue;
    }
    const int n = q->n++;
    q->pixel[n] = k;
    q->first_index[n] = first_index;
    q->first_inv[n] = first_inv;
    q->translucent[n] = first_translucent;
  }
  if (q->n == 0) return;

  // The queued walks, four at a time, from sample 1 on.
  Lanes ln;
  int next = 0, active = 0;
  auto refill = [&](int j) {
    if (next == q->n) {
      // Parked: a sample that never crosses (r = +inf) nor ends (k never reaches -1), at
      // pixel 0.
      ln.center[j] = 0.5, ln.major_a[j] = 0, ln.major_d[j] = 1, ln.minor_a[j] = 0;
      ln.minor_d[j] = 0, ln.ra[j] = kInf, ln.dr[j] = 0, ln.step[j] = 0, ln.k[j] = 0;
      ln.last[j] = -1, ln.major_stride[j] = 0, ln.minor_stride[j] = 0, ln.major_max[j] = 0;
      ln.minor_max[j] = 0, ln.pixel[j] = -1;
      return;
    }
    const int e = next++;
    const int k = q->pixel[e];
    const bool x_major = cs->x_major[k] != 0;
    ln.center[j] = cs->first_center[k];
    ln.major_a[j] = cs->major_a[k];
    ln.major_d[j] = cs->major_d[k];
    ln.minor_a[j] = cs->minor_a[k];
    ln.minor_d[j] = cs->minor_d[k];
    ln.ra[j] = l.ra[k];
    ln.dr[j] = cs->dr[k];
    ln.step[j] = cs->step[k];
    ln.k[j] = 1;
    ln.last[j] = cs->interior[k] + 1;
    ln.major_stride[j] = x_major ? 1 : rw;
    ln.minor_stride[j] = x_major ? rw : 1;
    ln.major_max[j] = x_major ? rw - 1 : rh - 1;
    ln.minor_max[j] = x_major ? rh - 1 : rw - 1;
    ln.prev_s[j] = 0.0;
    ln.prev_r[j] = l.ra[k];
    ln.prev_inv[j] = q->first_inv[e];
    ln.prev_index[j] = q->first_index[e];
    ln.translucent[j] = q->translucent[e];
    ln.pixel[j] = k;
    ++active;
  };
  for (int j = 0; j < 4; ++j) refill(j);
  const I4 izero{0, 0, 0, 0};
  const V4 one = vsplat(1.0);
  while (active > 0) {
    // One interior sample per lane: walk_samples_fast's loop body.
    const V4 center = vload<V4>(ln.center);
    const V4 s = (center - vload<V4>(ln.major_a)) / vload<V4>(ln.major_d);
    const V4 r = vload<V4>(ln.ra) + s * vload<V4>(ln.dr);
    const V4 minor = vload<V4>(ln.minor_a) + s * vload<V4>(ln.minor_d);
    // Converted, then clamped: floor and truncation give the same clamped pixel (they differ only
    // in (-1, 0) and below, which both clamp to 0).
    I4 major_i = to_int_lanes<kToInt>(center), minor_i = to_int_lanes<kToInt>(minor);
    const I4 major_max = vload<I4>(ln.major_max), minor_max = vload<I4>(ln.minor_max);
    major_i = major_i < izero ? izero : (major_i > major_max ? major_max : major_i);
    minor_i = minor_i < izero ? izero : (minor_i > minor_max ? minor_max : minor_i);
    const I4 index = major_i * vload<I4>(ln.major_stride) + minor_i * vload<I4>(ln.minor_stride);
    const V4 inv{inv_depth[index[0]], inv_depth[index[1]], inv_depth[index[2]],
                 inv_depth[index[3]]};
    const I4 translucent{translucent_at[index[0]], translucent_at[index[1]],
                         translucent_at[index[2]], translucent_at[index[3]]};
    vstore(ln.translucent, vload<I4>(ln.translucent) | translucent);
    const M4 crossed = r < inv;
    const V4 k1 = vload<V4>(ln.k) + one;
    const M4 done = crossed | (k1 == vload<V4>(ln.last));
    vstore(ln.center, center + vload<V4>(ln.step));
    vstore(ln.k, k1);
    // The previous samples the finished lanes' crossings need, before this step's replace them.
    const V4 prev_s = vload<V4>(ln.prev_s), prev_r = vload<V4>(ln.prev_r),
             prev_inv = vload<V4>(ln.prev_inv);
    const I4 prev_index = vload<I4>(ln.prev_index);
    vstore(ln.prev_s, s);
    vstore(ln.prev_r, r);
    vstore(ln.prev_inv, inv);
    vstore(ln.prev_index, index);
    if (!any_lane(done)) continue;
    for (int j = 0; j < 4; ++j) {
      if (!done[j]) continue;
      const int k = ln.pixel[j];
      const Segment g = end_view(l, k);
      WalkResult res;
      res.color = p.background;
      const Segment::Sample cur{s[j], r[j], index[j]};
      if (crossed[j]) {
        finish_crossing<false>(ref, p, g, {prev_s[j], prev_r[j], prev_index[j]}, prev_inv[j], cur,
                               inv[j], &res);
      } else {
        // In front up to the last interior sample: then B.
        const int end_index = cs->end_index[k];
        const double end_inv = inv_depth[end_index];
        if (l.rb[k] < end_inv)
          finish_crossing<false>(ref, p, g, cur, inv[j], {1.0, l.rb[k], end_index}, end_inv, &res);
        else
          finish_in_front(p, g, l.rb[k], end_inv,
                          (ln.translucent[j] | translucent_at[end_index]) != 0, &res);
      }
      store_walk(res, row_start + static_cast<size_t>(k), f.out);
      --active;
      refill(j);
    }
  }
}

}  // namespace lanes

// Rows [y0, y1) of the fast path with the 4-lane set-up of f.kernel (kVec4 or kVec4Generic) and
// the walk in lanes.
template <lanes::ToInt kToInt>
[[gnu::always_inline]] inline void fast_rows_in_lanes(const FastFrame& f, int y0, int y1) {
  const int w = f.out->width;
  SegmentLanes l;
  lanes::ChunkSegments cs;
  std::fill_n(cs.background, kLaneChunk, f.params.background);
  std::fill_n(cs.infinity, kLaneChunk, kInf);
  lanes::Queue q;
  for (int y = y0; y < y1; ++y) {
    const Vec3& row = f.rays.row[static_cast<size_t>(y)];
    for (int x0 = 0; x0 < w; x0 += kLaneChunk) {
      const int count = std::min(kLaneChunk, w - x0);
      set_up_segments(f.kernel, f.sc, f.rays.cx.data() + x0, f.rays.cy.data() + x0,
                      f.rays.cz.data() + x0, row, count, &l);
      lanes::walk_chunk<kToInt>(f, l, count, static_cast<size_t>(y) * w + x0, &cs, &q);
    }
  }
}

// Rows [y0, y1) of the fast path: the set-up by f.kernel, then each pixel's walk.
template <bool kInlineFloor>
[[gnu::always_inline]] inline void fast_rows(const FastFrame& f, int y0, int y1) {
  const int w = f.out->width;
  SegmentLanes lanes;
  for (int y = y0; y < y1; ++y) {
    const Vec3& row = f.rays.row[static_cast<size_t>(y)];
    if (f.kernel == SegmentKernel::kScalar) {
      for (int x = 0; x < w; ++x) {
        const size_t c = static_cast<size_t>(x);
        const Vec3 d = Vec3{f.rays.cx[c], f.rays.cy[c], f.rays.cz[c]} + row;
        store(walk_scalar<kInlineFloor>(f.ref, f.proj, f.params, f.fc, d),
              static_cast<size_t>(y) * w + x, f.out);
      }
      continue;
    }
    for (int x0 = 0; x0 < w; x0 += kLaneChunk) {
      const int count = std::min(kLaneChunk, w - x0);
      set_up_segments(f.kernel, f.sc, f.rays.cx.data() + x0, f.rays.cy.data() + x0,
                      f.rays.cz.data() + x0, row, count, &lanes);
      for (int k = 0; k < count; ++k)
        store(walk_lane<kInlineFloor>(f.ref, f.params, lanes, k),
              static_cast<size_t>(y) * w + x0 + k, f.out);
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
#define IBRAC_HAS_AVX2_WALK 1
// The same rows compiled for AVX2 (the CPUs that run the 4-lane set-up): flatten inlines the whole
// walk here, so that std::floor and std::ceil become one rounding instruction (exact, as the
// libm call and floor_of's truncation are) and every operation gets AVX's encodings. The
// arithmetic is the same IEEE binary64 operations in the same order; "avx2" does not enable FMA
// (and -ffp-contract=off forbids contraction anyway). Tested against the plain walk with every
// kernel (epipolar_walk_test.cpp).
[[gnu::target("avx2"), gnu::flatten]] void fast_rows_avx2(const FastFrame& f, int y0, int y1) {
  fast_rows_in_lanes<lanes::ToInt::kConvert>(f, y0, y1);
}
#endif

// The same rows without a target attribute (kVec4Generic): each 32-byte vector operation becomes
// two 16-byte ones, SSE2's on x86-64 and SIMD128's f64x2 in WebAssembly (web/wasm builds with
// -msimd128), and doubles become pixel coordinates by lanes::ToInt::kFloorBits (adds, a compare
// and a shuffle, no conversion instruction). Selects are bitwise and/or, or f64x2.pmin/pmax where
// Clang sees `b < a ? b : a` (the same choice, NaNs and signed zeros included); neither target has
// FMA (WebAssembly's relaxed madd needs -mrelaxed-simd; -ffp-contract=off forbids contraction).
[[gnu::flatten]] void fast_rows_generic(const FastFrame& f, int y0, int y1) {
  fast_rows_in_lanes<lanes::ToInt::kFloorBits>(f, y0, y1);
}

}  // namespace

WalkResult walk_pixel(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                      const Camera& camera, int x, int y, Traversal traversal) {
  return walk(ref, proj, p, FrameConstants(ref, proj, p, camera), camera, x, y, traversal);
}

LaneState plain_segment_setup(const Reference& ref, const WalkParams& p, const Camera& camera,
                              int x, int y, SegmentLanes* out, int k) {
  const ReferenceProjection proj(ref.camera);
  const FrameConstants fc(ref, proj, p, camera);
  Segment g;
  WalkResult res;
  if (!setup_segment<false>(ref, proj, p, fc, camera.pixel_ray(x, y), &g, &res))
    return res.cls == PixelClass::kDefiniteMiss ? LaneState::kMissesBounds
                                                : LaneState::kUnseenStart;
  out->t1[k] = g.t1;
  out->ta[k] = g.ta;
  out->tb[k] = g.tb;
  out->wa[k] = g.wa;
  out->wb[k] = g.wb;
  out->ra[k] = g.ra;
  out->rb[k] = g.rb;
  out->ua[k] = g.ua;
  out->va[k] = g.va;
  out->ub[k] = g.ub;
  out->vb[k] = g.vb;
  out->du[k] = g.du;
  out->dv[k] = g.dv;
  return LaneState::kWalk;
}

void lane_segment_setup(SegmentKernel kernel, const Reference& ref, const WalkParams& p,
                        const Camera& camera, int x0, int y, int count, SegmentLanes* out) {
  const ReferenceProjection proj(ref.camera);
  const FrameConstants fc(ref, proj, p, camera);
  const FrameRays rays(camera);
  IBRAC_CHECK(count >= 0 && count <= kLaneChunk && x0 >= 0 && x0 + count <= camera.width);
  // From any x0: copies, padded as the kernels need.
  double dx[kLaneChunk + 4] = {}, dy[kLaneChunk + 4] = {}, dz[kLaneChunk + 4] = {};
  for (int k = 0; k < count; ++k) {
    dx[k] = rays.cx[static_cast<size_t>(x0 + k)];
    dy[k] = rays.cy[static_cast<size_t>(x0 + k)];
    dz[k] = rays.cz[static_cast<size_t>(x0 + k)];
  }
  set_up_segments(kernel, segment_constants(ref, proj, p, fc), dx, dy, dz,
                  rays.row[static_cast<size_t>(y)], count, out);
}

void extract(const Reference& ref, const WalkParams& params, const Camera& camera,
             const RowRunner& rows, Extraction* out, Traversal traversal) {
  extract_with_kernel(best_segment_kernel(), ref, params, camera, rows, out, traversal);
}

void extract_with_kernel(SegmentKernel kernel, const Reference& ref, const WalkParams& params,
                         const Camera& camera, const RowRunner& rows, Extraction* out,
                         Traversal traversal) {
  const int w = camera.width, h = camera.height;
  const size_t n = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  // Sized, not filled: every path below stores every pixel (store()), so an Extraction reused
  // frame after frame keeps its storage and is written once a frame, not twice.
  out->cls.resize(n);
  out->reason.resize(n);
  out->color.width = w;
  out->color.height = h;
  out->color.pixels.resize(n);
  out->has_estimate.resize(n);
  out->depth.resize(n);
  const ReferenceProjection proj(ref.camera);
  const FrameConstants fc(ref, proj, params, camera);
  // kHierarchical takes the fast path (same results; tested against the plain walk) unless the
  // frame is the reference's own view (6.0).
  const bool fast = traversal == Traversal::kHierarchical && !fc.same_camera;
  // The list of possible hits is gathered by the rows' own calls (rebuild_possible_hits' list).
  PossibleHitBands hits(h);
  if (!fast) {
    parallel_rows(h, rows, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < w; ++x)
          store(walk(ref, proj, params, fc, camera, x, y, traversal),
                static_cast<size_t>(y) * w + x, out);
      hits.collect(out->cls.data(), w, y0, y1);
    });
  } else {
    const FrameRays rays(camera);
    const SegmentConstants sc = segment_constants(ref, proj, params, fc);
    const FastFrame f{ref, params, proj, fc, rays, sc, kernel, out};
    const auto classify = [&](int y0, int y1) {
#ifdef IBRAC_HAS_AVX2_WALK
      if (kernel == SegmentKernel::kVec4) return fast_rows_avx2(f, y0, y1);
#endif
      if (kernel == SegmentKernel::kVec4Generic) return fast_rows_generic(f, y0, y1);
#ifdef __wasm__
      // WebAssembly has a floor instruction (f64.floor): std::floor is one, no libm call.
      fast_rows<false>(f, y0, y1);
#else
      fast_rows<true>(f, y0, y1);
#endif
    };
    parallel_rows(h, rows, [&](int y0, int y1) {
      classify(y0, y1);
      hits.collect(out->cls.data(), w, y0, y1);
    });
  }
  hits.gather(&out->possible_hits);
}

}  // namespace ibrac
