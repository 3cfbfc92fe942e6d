// The lane kernels of segment_lanes.h. Every line mirrors a line of the scalar set-up in
// walk_plain.h (setup_segment, clip_linear) and of clip_ray_to_box (base/vec3.h); the
// comments name which, and say how each branch became a select.
#include "decoder/segment_lanes.h"

#include <cstring>
#include <limits>

// GCC warns that a 32-byte vector passed by value changes the ABI outside AVX code; every helper
// here is always_inline into its kernel, so no such call exists (checked with objdump: the
// kernels call nothing).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace ibrac {
namespace {

using V2 = double __attribute__((vector_size(16)));
using V4 = double __attribute__((vector_size(32)));

template <class V>
using Mask = decltype(V{} < V{});  // all ones where true, per lane

template <class V>
constexpr int kLanes = sizeof(V) / sizeof(double);

// Written out per width, not as a loop over v[i]: Clang (WebAssembly) kept such a loop, through
// memory, inside the kernel's loop.
template <class V>
[[gnu::always_inline]] inline V splat(double s) {
  static_assert(kLanes<V> == 2 || kLanes<V> == 4);
  if constexpr (kLanes<V> == 2)
    return V{s, s};
  else
    return V{s, s, s, s};
}

template <class V>
[[gnu::always_inline]] inline V load(const double* p) {
  V v;
  std::memcpy(&v, p, sizeof(V));
  return v;
}

template <class V>
[[gnu::always_inline]] inline void store(double* p, V v) {
  std::memcpy(p, &v, sizeof(V));
}

// m ? a : b per lane, as bits (both compilers' vector extensions cast same-size vectors bitwise).
template <class V>
[[gnu::always_inline]] inline V select(Mask<V> m, V a, V b) {
  using M = Mask<V>;
  return (V)((m & (M)a) | (~m & (M)b));
}

// std::max(a, b) is `a < b ? b : a` and std::min(a, b) is `b < a ? b : a`: the same comparisons,
// so that NaNs and signed zeros pick the operand the scalar code picks.
template <class V>
[[gnu::always_inline]] inline V std_max(V a, V b) {
  return select<V>(a < b, b, a);
}
template <class V>
[[gnu::always_inline]] inline V std_min(V a, V b) {
  return select<V>(b < a, b, a);
}

// clip_linear: where a1 > 0, lo = max(lo, -a0 / a1); where a1 < 0, hi = min(hi, -a0 / a1); where
// neither (a1 zero, or NaN) and a0 < 0, lo = +inf. The quotient is computed in every lane and
// used only where the scalar code computes it.
template <class V>
[[gnu::always_inline]] inline void clip_linear_lanes(double a0, V a1, V* lo, V* hi) {
  const V q = splat<V>(-a0) / a1;
  const Mask<V> pos = a1 > 0, neg = a1 < 0;
  *lo = select<V>(pos, std_max<V>(*lo, q), *lo);
  *hi = select<V>(neg, std_min<V>(*hi, q), *hi);
  if (a0 < 0) *lo = select<V>(~pos & ~neg, splat<V>(std::numeric_limits<double>::infinity()), *lo);
}

template <class V>
[[gnu::always_inline]] inline bool any_lane(Mask<V> m) {
  if constexpr (kLanes<V> == 2)
    return (m[0] | m[1]) != 0;
  else
    return ((m[0] | m[1]) | (m[2] | m[3])) != 0;
}

// The constants are splatted once per call, before the loop: inside it the compiler would reload
// and re-broadcast them after every store (the stores might alias them).
template <class V>
[[gnu::always_inline]] inline void set_up_lanes(const SegmentConstants& c, const double* dx,
                                                const double* dy, const double* dz, const Vec3& row,
                                                int count, SegmentLanes* out) {
  constexpr int n = kLanes<V>;
  const V zero = splat<V>(0.0), one = splat<V>(1.0);
  const V inf = splat<V>(std::numeric_limits<double>::infinity());
  V slab_lo[3], slab_hi[3];
  bool outside[3];
  for (int axis = 0; axis < 3; ++axis) {
    slab_lo[axis] = splat<V>(c.slab_lo[axis]);
    slab_hi[axis] = splat<V>(c.slab_hi[axis]);
    outside[axis] = c.outside[axis];
  }
  const V rx[3] = {splat<V>(c.row_x.x), splat<V>(c.row_x.y), splat<V>(c.row_x.z)};
  const V ry[3] = {splat<V>(c.row_y.x), splat<V>(c.row_y.y), splat<V>(c.row_y.z)};
  const V rw[3] = {splat<V>(c.row_w.x), splat<V>(c.row_w.y), splat<V>(c.row_w.z)};
  const V ray_row[3] = {splat<V>(row.x), splat<V>(row.y), splat<V>(row.z)};
  const V h0x = splat<V>(c.h0x), h0y = splat<V>(c.h0y), h0w = splat<V>(c.h0w);
  const V width = splat<V>(c.width), height = splat<V>(c.height);
  const double near_a0 = c.near_a0, right_a0 = c.right_a0, bottom_a0 = c.bottom_a0;
  const double h0x_s = c.h0x, h0y_s = c.h0y;
  for (int i = 0; i < count; i += n) {
    // Camera::pixel_ray: (forward + right * a) + up * b.
    const V d[3] = {load<V>(dx + i) + ray_row[0], load<V>(dy + i) + ray_row[1],
                    load<V>(dz + i) + ray_row[2]};
    // 6.1, clip_ray_to_box(bounds, origin, d, 0, inf): per axis, a zero component leaves the
    // interval as it is (a miss if the origin is outside that slab); otherwise the slab's two
    // parameters, swapped if ta > tb, narrow it.
    V lo = zero, hi = inf;
    Mask<V> miss = zero < zero;  // all false
#pragma GCC unroll 3
    for (int axis = 0; axis < 3; ++axis) {
      const Mask<V> flat = d[axis] == zero;
      const V ta = slab_lo[axis] / d[axis], tb = slab_hi[axis] / d[axis];
      const Mask<V> swap = ta > tb;
      const V first = select<V>(swap, tb, ta), second = select<V>(swap, ta, tb);
      lo = select<V>(flat, lo, std_max<V>(lo, first));
      hi = select<V>(flat, hi, std_min<V>(hi, second));
      if (outside[axis]) miss |= flat;
    }
    const Mask<V> hits = ~miss & (lo <= hi);
    using M = Mask<V>;
    if (!any_lane<V>(hits)) {
      // Every lane misses the bounds (most of a frame's background): 6.2 and 6.3 are not needed,
      // and the other outputs are not read for a lane that does not walk.
      const M none = hits;
      std::memcpy(out->state + i, &none, sizeof(M));
      continue;
    }
    const V t0 = lo, t1 = hi;

    // 6.2: h1 = (d . row_x, d . row_y, d . row_w), each as vec3.h's dot: (x*x + y*y) + z*z.
    const V h1x = d[0] * rx[0] + d[1] * rx[1] + d[2] * rx[2];
    const V h1y = d[0] * ry[0] + d[1] * ry[1] + d[2] * ry[2];
    const V h1w = d[0] * rw[0] + d[1] * rw[1] + d[2] * rw[2];
    V ta = t0, tb = t1;
    clip_linear_lanes<V>(near_a0, h1w, &ta, &tb);
    clip_linear_lanes<V>(h0x_s, h1x, &ta, &tb);
    clip_linear_lanes<V>(right_a0, width * h1w - h1x, &ta, &tb);
    clip_linear_lanes<V>(h0y_s, h1y, &ta, &tb);
    clip_linear_lanes<V>(bottom_a0, height * h1w - h1y, &ta, &tb);
    const Mask<V> unseen = ~(ta <= tb) | (ta > t0);

    // 6.3: the end points A and B.
    const V wa = h0w + ta * h1w, wb = h0w + tb * h1w;
    const V ua = (h0x + ta * h1x) / wa, va = (h0y + ta * h1y) / wa;
    const V ub = (h0x + tb * h1x) / wb, vb = (h0y + tb * h1y) / wb;
    store(out->t1 + i, t1);
    store(out->ta + i, ta);
    store(out->tb + i, tb);
    store(out->wa + i, wa);
    store(out->wb + i, wb);
    store(out->ua + i, ua);
    store(out->va + i, va);
    store(out->ub + i, ub);
    store(out->vb + i, vb);
    store(out->ra + i, one / wa);
    store(out->rb + i, one / wb);
    store(out->du + i, ub - ua);
    store(out->dv + i, vb - va);
    // LaneState per lane, from the masks (all ones or zero) without a branch.
    const M walk = hits & ~unseen, unseen_start = hits & unseen;
    const M state = (walk & static_cast<int64_t>(LaneState::kWalk)) |
                    (unseen_start & static_cast<int64_t>(LaneState::kUnseenStart));
    std::memcpy(out->state + i, &state, sizeof(M));
  }
}

void set_up_vec2(const SegmentConstants& c, const double* dx, const double* dy, const double* dz,
                 const Vec3& row, int count, SegmentLanes* out) {
  set_up_lanes<V2>(c, dx, dy, dz, row, count, out);
}

// 4 lanes for the baseline instruction set (kVec4Generic): the compiler splits each 32-byte
// operation into two 16-byte ones, the same IEEE operations lane for lane.
void set_up_vec4_generic(const SegmentConstants& c, const double* dx, const double* dy,
                         const double* dz, const Vec3& row, int count, SegmentLanes* out) {
  set_up_lanes<V4>(c, dx, dy, dz, row, count, out);
}

#if defined(__x86_64__) && defined(__GNUC__)
#define IBRAC_HAS_AVX2_CLONE 1
// AVX2 only: not "fma" (and not avx512f, which implies it), so that no contraction is possible
// even if -ffp-contract=off were dropped.
[[gnu::target("avx2")]] void set_up_vec4(const SegmentConstants& c, const double* dx,
                                         const double* dy, const double* dz, const Vec3& row,
                                         int count, SegmentLanes* out) {
  set_up_lanes<V4>(c, dx, dy, dz, row, count, out);
}
#endif

}  // namespace

bool segment_kernel_available(SegmentKernel k) {
  switch (k) {
    case SegmentKernel::kScalar:
    case SegmentKernel::kVec2:
    case SegmentKernel::kVec4Generic:
      return true;
    case SegmentKernel::kVec4:
#ifdef IBRAC_HAS_AVX2_CLONE
      return __builtin_cpu_supports("avx2");
#else
      return false;
#endif
  }
  return false;
}

SegmentKernel best_segment_kernel() {
  // x86-64 without AVX2 takes the set-up in 2 lanes and the scalar walk (measured faster there
  // than the 4-lane walk in SSE2 pairs: docs/results.md, "R_I's lanes in WebAssembly SIMD128").
  // WebAssembly with SIMD128 walks in 4 lanes, as pairs of f64x2 (same section); built without
  // it, the scalar set-up (2 lanes of scalar code measured slower: "R_I fast path").
#if defined(__x86_64__)
  static const SegmentKernel best =
      segment_kernel_available(SegmentKernel::kVec4) ? SegmentKernel::kVec4 : SegmentKernel::kVec2;
#elif defined(__wasm_simd128__)
  static const SegmentKernel best = SegmentKernel::kVec4Generic;
#else
  static const SegmentKernel best = SegmentKernel::kScalar;
#endif
  return best;
}

void set_up_segments(SegmentKernel kernel, const SegmentConstants& c, const double* dx,
                     const double* dy, const double* dz, const Vec3& row, int count,
                     SegmentLanes* out) {
#ifdef IBRAC_HAS_AVX2_CLONE
  if (kernel == SegmentKernel::kVec4) return set_up_vec4(c, dx, dy, dz, row, count, out);
#endif
  if (kernel == SegmentKernel::kVec4Generic)
    return set_up_vec4_generic(c, dx, dy, dz, row, count, out);
  set_up_vec2(c, dx, dy, dz, row, count, out);
}

}  // namespace ibrac
