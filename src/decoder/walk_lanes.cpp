// R_I in lanes: the rows of SegmentKernel::kVec4 (compiled for AVX2) and kVec4Generic (the
// same source for the baseline instruction set: SSE2 natively, SIMD128 in WebAssembly). Apart
// from the scalar walk (walk_fast.h) because only these rows use the vector extensions, the
// AVX2 target attribute and the -Wpsabi pragma; they inline the scalar walk for every pixel
// whose walk does not go to the lanes.
#include "decoder/walk_lanes.h"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

// GCC warns that a 32-byte vector passed by value changes the ABI outside AVX code; the lane
// walk's helpers are always inlined into the rows that use them, so no such call exists.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace ibrac::walk_internal {
namespace {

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
// The or of the four lanes, as an unsigned integer: the two halves or-ed first, one vector or
// and two extractions instead of four.
[[gnu::always_inline]] inline uint64_t or_lanes(M4 m) {
  using M2 = int64_t __attribute__((vector_size(16)));
  M2 lo, hi;
  std::memcpy(&lo, &m, sizeof(M2));
  std::memcpy(&hi, reinterpret_cast<const char*>(&m) + sizeof(M2), sizeof(M2));
  const M2 both = lo | hi;
  return static_cast<uint64_t>(both[0] | both[1]);
}
[[gnu::always_inline]] inline bool any_lane(M4 m) {
  return or_lanes(m) != 0;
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
    if constexpr (kToInt == ToInt::kConvert) {
      // Both masks' bits at once in the AVX2 rows: walking lane j gives bit j, unseen lane j bit
      // 4 + j, or-ed over the lanes as any_lane does (fewer instructions at 2 and 10 degrees;
      // in the generic rows, compiled for SSE2, this came out 0.4% more at 2 degrees).
      const uint64_t bits = or_lanes((walking & M4{1, 2, 4, 8}) | (unseen & M4{16, 32, 64, 128}));
      cs->walking |= (bits & 15) << i;
      cs->unseen |= (bits >> 4) << i;
    } else {
      cs->walking |= static_cast<uint64_t>((walking[0] & 1) | (walking[1] & 2) | (walking[2] & 4) |
                                           (walking[3] & 8))
                     << i;
      cs->unseen |= static_cast<uint64_t>((unseen[0] & 1) | (unseen[1] & 2) | (unseen[2] & 4) |
                                          (unseen[3] & 8))
                    << i;
    }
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
      // The AVX2 rows read the bound without the loops (fewer instructions at 2 and 10 degrees
      // on both scenes); the generic rows keep the loop (with max_inv_over_2x2 they came out
      // 0.2-0.3% more instructions at 10 degrees).
      const int x0 = cs->box_x0[k], x1 = cs->box_x1[k], y0 = cs->box_y0[k], y1 = cs->box_y1[k];
      const double bound = kToInt == ToInt::kConvert ? max_inv_over_2x2(ref, x0, x1, y0, y1)
                                                     : max_inv_over(ref, x0, x1, y0, y1);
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

}  // namespace

#ifdef IBRAC_HAS_AVX2_WALK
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

}  // namespace ibrac::walk_internal
