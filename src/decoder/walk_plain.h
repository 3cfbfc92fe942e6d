// R_I's plain walk (docs/bitstream.md 6.1-6.6; the step numbers below refer to it) and the pieces
// that every faster walk shares with it: the ray's clip and the projected segment (6.1-6.3), the
// crossing and its color (6.5, 6.6), the end of 6.4, and the pyramid's bound.
//
// Internal to R_I (epipolar_walk.cpp, walk_fast.h, walk_lanes.cpp), not an API: everything is
// inline, so that each walk's translation unit sees the whole of it, the lanes' flattened rows
// (walk_lanes.cpp) included. The fast walks are tested against walk_samples' plain traversal
// (walk_pixel, Traversal::kPlain) bit for bit, so a change here is a change of the format.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "decoder/epipolar_walk.h"

namespace ibrac::walk_internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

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
// corrected with the exact comparison so that every traversal sees the same count. Always
// inlined: the plain walk called it once a pixel when it stopped being file-local (+1.1%
// instructions in extract's plain traversal).
template <bool kFast>
[[gnu::always_inline]] inline int64_t count_centers(double c1, double step, double b) {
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
inline double max_inv_over(const Reference& ref, int x0, int x1, int y0, int y1) {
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

// max_inv_over without its loops where the level is not clamped to the coarsest (spans up to 32
// pixels): there the span is at most a block's side, so the box touches at most two blocks per
// axis, and the four reads of blocks (bx0, by0) to (bx1, by1), repeated where bx1 == bx0 or
// by1 == by0, give the loop's maximum (a maximum of non-negative values, in any order; tested
// against max_inv_over). For the lane rows' whole-segment try: 49 instructions a look-up against
// the loop's 65 in the AVX2 rows (docs/results.md, "R_I's fixed cost per pixel"). The scalar
// walk keeps the loop: given this in its place, it stopped inlining the look-up (+3%).
[[gnu::always_inline]] inline double max_inv_over_2x2(const Reference& ref, int x0, int x1, int y0,
                                                      int y1) {
  const int span = std::max(x1 - x0, y1 - y0) + 1;
  const int level =
      std::max(0, static_cast<int>(std::bit_width(static_cast<unsigned>(span - 1))) - 1);
  if (level > kMaxInvLevels - 1) return max_inv_over(ref, x0, x1, y0, y1);
  const int shift = level + 1;
  const int bx0 = x0 >> shift, bx1 = x1 >> shift, by0 = y0 >> shift, by1 = y1 >> shift;
  const double* m = ref.max_inv[static_cast<size_t>(level)].data();
  const size_t mw = static_cast<size_t>(ref.max_inv_width[static_cast<size_t>(level)]);
  const double* row0 = m + static_cast<size_t>(by0) * mw;
  const double* row1 = m + static_cast<size_t>(by1) * mw;
  return std::max(std::max(std::max(0.0, row0[bx0]), row0[bx1]), std::max(row1[bx0], row1[bx1]));
}

// 6.4, end: in front all the way. A definite miss needs the ray to leave the bounds inside the
// reference image and clearly in front of what the last sample's pixel shows: the last sample is
// an exact point, the reference a pixel-center sample, and on a surface seen at a grazing angle
// the two differ by more than the ray's distance to it.
inline void finish_in_front(const WalkParams& p, const Segment& g, double last_r, double last_inv,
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

}  // namespace ibrac::walk_internal
