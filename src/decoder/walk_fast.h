// R_I's fast scalar walk (Traversal::kHierarchical): each pixel's walk after the scalar or the
// 2-lane set-up, and of every pixel the 4-lane rows do not walk in lanes. The interior samples
// without Segment::sample's branches, the pyramid's skips, the segment from the lanes' end points
// (walk_lane), the rows (fast_rows), and what the fast rows share (FrameRays, FastFrame, store).
//
// Internal to R_I and inline, as walk_plain.h: walk_lanes.cpp's flattened rows inline this walk
// for the pixels they do not walk in lanes. Every result is the plain walk's, bit for bit
// (tested against walk_pixel(kPlain) with every kernel, epipolar_walk_test.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "decoder/epipolar_walk.h"
#include "decoder/segment_lanes.h"
#include "decoder/walk_plain.h"

namespace ibrac::walk_internal {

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
inline SegmentConstants segment_constants(const Reference& ref, const ReferenceProjection& proj,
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

inline void store(const WalkResult& r, size_t i, Extraction* out) {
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

}  // namespace ibrac::walk_internal
