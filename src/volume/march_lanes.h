// The volume ray caster's trilinear reads in SIMD lanes (volume_renderer.cpp's march, kLanes):
// the three axes of a sample's position at once, the x-lerps of the rows a read needs four or
// eight at a time, and the gradient's six neighbours in three vector lerps; the march's samples
// four at a time along the ray (SampleBatch), and the macro-cell walk's exits (CellWalk).
//
// Every value is the one the scalar reads (VolumeRenderer's axis_read, row_lerps, yz_lerps and
// gradient_shared) compute: the same IEEE operations on the same operands, lane by lane, in the
// same order (a lerp is still a - b, times f, plus a; no FMA: the build forbids contraction and
// neither SSE2 nor AVX2 has it). Only where a value is computed changes, and a few values are
// computed twice in different lanes (the same floats). GCC's vector extensions, not intrinsics, so
// that one source compiles to SSE2 by default and to AVX2 in the clone that the renderer chooses
// at run time (VolumeRenderer::MarchKernel); VolumeRenderer.LaneMarchMatchesTheScalarMarch
// checks the whole march bit for bit.
//
// Internal to src/volume; the offsets are 32-bit, so the renderer takes this path only for grids of
// fewer than 2^31 voxels.
#pragma once

#include <cstdint>
#include <cstring>

// Every function here is inlined, so the vectors' calling convention (which differs with and
// without AVX) never applies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace ibrac::march_lanes {

typedef double V4d __attribute__((vector_size(32)));
typedef double V2d __attribute__((vector_size(16)));
typedef float V4f __attribute__((vector_size(16)));
typedef float V8f __attribute__((vector_size(32)));
typedef float V2f __attribute__((vector_size(8)));
typedef int32_t V4i __attribute__((vector_size(16)));
typedef int64_t V4l __attribute__((vector_size(32)));

// What the reads need of the grid: lane a is axis a (x, y, z), lane 3 is unused (all zero).
struct Grid {
  const float* voxels = nullptr;
  int64_t dx = 0, dy = 0, dz = 0;  // VolumeRenderer::next_: the stride, or 0 on a one-voxel axis
  V4d hi = {};                     // n - 1 per axis, the largest index a read is clamped to
  V4i last = {};                   // the largest lower corner of a trilinear cell
  V4i stride = {};                 // index step per axis
  V4i next = {};                   // dx, dy, dz as lanes
  // The rows the gradient's y and z neighbours read, from the center's lower corner
  // (gradient_units; set by set_gradient_rows, once per ray rather than per sample).
  int64_t grad_a[8] = {}, grad_b[8] = {};
};

inline void set_gradient_rows(Grid* g) {
  const int64_t dy = g->dy, dz = g->dz;
  const int64_t a[8] = {dy, dz + dy, -dy, dz - dy, dz, 2 * dz, -dz, 0};
  const int64_t b[8] = {2 * dy, 2 * dy + dz, 0, dz, dz + dy, 2 * dz + dy, dy - dz, dy};
  std::memcpy(g->grad_a, a, sizeof a);
  std::memcpy(g->grad_b, b, sizeof b);
}

// One axis read per lane (VolumeRenderer::AxisRead): the clamped lower corner's offset into the
// voxels and the fraction.
struct Reads {
  V4i offset;
  V4f f;
};

// Four int32 as four doubles (exact). Written out, lane by lane: GCC 12 makes
// __builtin_convertvector(V4i -> V4d) two 128-bit conversions, a shuffle and an insert even
// with AVX, but this one VCVTDQ2PD ymm.
[[gnu::always_inline]] inline V4d to_doubles(V4i i) {
  return V4d{static_cast<double>(i[0]), static_cast<double>(i[1]), static_cast<double>(i[2]),
             static_cast<double>(i[3])};
}

[[gnu::always_inline]] inline Reads axis_reads(const Grid& g, V4d u) {
  // clamp_to_index_range's MAXSD(0, p) then MINSD(hi, m), lane by lane: `0 > p ? 0 : p` and
  // `hi < m ? hi : m` are those instructions' definitions (NaN and -0 included).
  const V4d p = u - 0.5;
  const V4d zero = {};
  const V4d m = zero > p ? zero : p;
  const V4d c = g.hi < m ? g.hi : m;
  // static_cast<int> truncates, as CVTTPD2DQ; std::min(i, last) is `last < i ? last : i`.
  V4i i = __builtin_convertvector(c, V4i);
  i = g.last < i ? g.last : i;
  return {i * g.stride, __builtin_convertvector(c - to_doubles(i), V4f)};
}

[[gnu::always_inline]] inline const float* corner(const Grid& g, const Reads& r) {
  // voxels_ + x.offset + y.offset + z.offset, as the scalar read adds them (64-bit).
  return g.voxels + int64_t{r.offset[0]} + int64_t{r.offset[1]} + int64_t{r.offset[2]};
}

// f in every lane (written out: `V8f{} + f` would be an addition, which turns -0 into +0).
[[gnu::always_inline]] inline V4f broadcast4(float f) {
  return V4f{f, f, f, f};
}
[[gnu::always_inline]] inline V8f broadcast8(float f) {
  return V8f{f, f, f, f, f, f, f, f};
}

// Row k's pair (v[o[k]], v[o[k] + dx]); with kUnitX (dx == 1, the x axis has several voxels)
// its 8 bytes, loaded at once, as the bits of a double.
template <bool kUnitX>
[[gnu::always_inline]] inline double row_pair(const float* v, int64_t o, int64_t dx) {
  float p[2];
  if constexpr (kUnitX) {
    (void)dx;
    std::memcpy(p, v + o, sizeof p);
  } else {
    p[0] = v[o];
    p[1] = v[o + dx];
  }
  double bits;
  std::memcpy(&bits, p, sizeof bits);
  return bits;
}

// Rows at v + o[k], each lerped along x by f[k]: v[o] + (v[o + dx] - v[o]) * f, lane k.
template <bool kUnitX>
[[gnu::always_inline]] inline V4f lerp4(const float* v, int64_t dx, const int64_t (&o)[4], V4f f) {
  const V4f a =
      reinterpret_cast<V4f>(V2d{row_pair<kUnitX>(v, o[0], dx), row_pair<kUnitX>(v, o[1], dx)});
  const V4f b =
      reinterpret_cast<V4f>(V2d{row_pair<kUnitX>(v, o[2], dx), row_pair<kUnitX>(v, o[3], dx)});
  const V4f lo = __builtin_shufflevector(a, b, 0, 2, 4, 6);
  const V4f hi = __builtin_shufflevector(a, b, 1, 3, 5, 7);
  return lo + (hi - lo) * f;
}

template <bool kUnitX>
[[gnu::always_inline]] inline V8f lerp8(const float* v, int64_t dx, const int64_t (&o)[8], V8f f) {
  // (Written out: GCC 12 at -O2 kept a loop over the rows, through the stack.)
  const double p[8] = {row_pair<kUnitX>(v, o[0], dx), row_pair<kUnitX>(v, o[1], dx),
                       row_pair<kUnitX>(v, o[2], dx), row_pair<kUnitX>(v, o[3], dx),
                       row_pair<kUnitX>(v, o[4], dx), row_pair<kUnitX>(v, o[5], dx),
                       row_pair<kUnitX>(v, o[6], dx), row_pair<kUnitX>(v, o[7], dx)};
  // Rows 0, 1, 4, 5 in the low 128 bits and 2, 3, 6, 7 in the high, so that taking the even
  // (odd) floats of each half, as SHUFPS does, gives the rows' first (second) voxels in order.
  const V8f ab = reinterpret_cast<V8f>(V4d{p[0], p[1], p[4], p[5]});
  const V8f cd = reinterpret_cast<V8f>(V4d{p[2], p[3], p[6], p[7]});
  const V8f lo = __builtin_shufflevector(ab, cd, 0, 2, 8, 10, 4, 6, 12, 14);
  const V8f hi = __builtin_shufflevector(ab, cd, 1, 3, 9, 11, 5, 7, 13, 15);
  return lo + (hi - lo) * f;
}

// A sample's trilinear read (VolumeRenderer::trilinear on the axis reads of u): the reads, the
// rows' x-lerps in the lanes c00, c01, c10, c11, and the value.
struct LaneSample {
  Reads r;
  V4f rows;
  float value;
};

template <bool kUnitX>
[[gnu::always_inline]] inline LaneSample lane_sample(const Grid& g, V4d u) {
  const Reads r = axis_reads(g, u);
  const float* v = corner(g, r);
  const int64_t o[4] = {0, g.dz, g.dy, g.dz + g.dy};
  const V4f rows = lerp4<kUnitX>(v, g.dx, o, broadcast4(r.f[0]));
  // yz_lerps: c0 = c00 + (c10 - c00) * fy and c1 = c01 + (c11 - c01) * fy in two lanes, then z.
  const V2f lo = __builtin_shufflevector(rows, rows, 0, 1);
  const V2f hi = __builtin_shufflevector(rows, rows, 2, 3);
  const V2f c = lo + (hi - lo) * r.f[1];
  return {r, rows, c[0] + (c[1] - c[0]) * r.f[2]};
}

// Four consecutive samples of one ray, k0 .. k0 + 3, read axis by axis (lane j: sample k0 + j), so
// that every operation of four samples' reads is one vertical vector operation and no lane is
// idle: what lane_sample gives for each of them (the position ou + (k * dt) * du as the march
// takes it, then axis_reads, the rows' x-lerps, the y and z lerps) and the value's bin. The march
// asks for the samples one at a time and takes them from the batch; samples past the ray's end or
// skipped over are read (clamped, so always inside the grid) and never used.
struct SampleBatch {
  V4i offset[3];           // axis a's Reads::offset, lane j for sample k0 + j
  V4f f[3];                // axis a's Reads::f
  V4f c00, c01, c10, c11;  // LaneSample::rows, lane j for sample k0 + j
  V4f value;
  V4i bin;  // VolumeRenderer's bin_of(value): the value scaled to [0, top_bin], truncated, clamped
};

// What a batch needs of the ray and the grid, each axis's scalar in all four lanes (set once per
// ray by batch_ray rather than broadcast in every batch).
struct BatchRay {
  V4d ou[3], du[3];  // the ray in voxel index units: ou + t * du
  V4d hi[3];         // Grid::hi
  V4i last[3];       // Grid::last
  V4i stride[3];     // Grid::stride
};

inline BatchRay batch_ray(const Grid& g, const double (&ou)[3], const double (&du)[3]) {
  BatchRay r;
  for (int a = 0; a < 3; ++a) {
    r.ou[a] = V4d{ou[a], ou[a], ou[a], ou[a]};
    r.du[a] = V4d{du[a], du[a], du[a], du[a]};
    r.hi[a] = V4d{g.hi[a], g.hi[a], g.hi[a], g.hi[a]};
    r.last[a] = V4i{g.last[a], g.last[a], g.last[a], g.last[a]};
    r.stride[a] = V4i{g.stride[a], g.stride[a], g.stride[a], g.stride[a]};
  }
  return r;
}

// axis_reads' operations for axis a of four samples (u: their positions on that axis).
[[gnu::always_inline]] inline void axis_reads4(const BatchRay& r, int a, V4d u, V4i* offset,
                                               V4f* f) {
  const V4d p = u - 0.5;
  const V4d zero = {};
  const V4d m = zero > p ? zero : p;
  const V4d c = r.hi[a] < m ? r.hi[a] : m;
  V4i i = __builtin_convertvector(c, V4i);
  i = r.last[a] < i ? r.last[a] : i;
  *offset = i * r.stride[a];
  *f = __builtin_convertvector(c - to_doubles(i), V4f);
}

template <bool kUnitX>
[[gnu::always_inline]] inline void sample_batch(const Grid& g, const BatchRay& r, int64_t k0,
                                                double dt, int32_t top_bin, SampleBatch* out) {
  SampleBatch& b = *out;  // written in place: a returned batch was copied (26 instructions)
  // The march's t_of(k) = double(k) * dt, then ou + t * du on each axis. double(k0) + j is
  // double(k0 + j) exactly (the march keeps k below 1e15 < 2^53), so t is the march's t.
  const double k = static_cast<double>(k0);
  const V4d t = (V4d{k, k, k, k} + V4d{0, 1, 2, 3}) * dt;
  for (int a = 0; a < 3; ++a) axis_reads4(r, a, r.ou[a] + t * r.du[a], &b.offset[a], &b.f[a]);
  // The lower corners' offsets: the grid has fewer than 2^31 voxels, so the 32-bit sum is the
  // scalar read's 64-bit one.
  const V4i base = b.offset[0] + b.offset[1] + b.offset[2];
  const int64_t o0 = base[0], o1 = base[1], o2 = base[2], o3 = base[3];
  const int64_t dy = g.dy, dz = g.dz;
  // Rows y0 (c00 in lanes 0-3, c01 in 4-7: z0, z1) and y1 (c10, c11), lerped along x.
  const int64_t r0[8] = {o0, o1, o2, o3, o0 + dz, o1 + dz, o2 + dz, o3 + dz};
  const int64_t r1[8] = {o0 + dy,      o1 + dy,      o2 + dy,      o3 + dy,
                         o0 + dz + dy, o1 + dz + dy, o2 + dz + dy, o3 + dz + dy};
  const V8f fx = __builtin_shufflevector(b.f[0], b.f[0], 0, 1, 2, 3, 0, 1, 2, 3);
  const V8f y0 = lerp8<kUnitX>(g.voxels, g.dx, r0, fx);
  const V8f y1 = lerp8<kUnitX>(g.voxels, g.dx, r1, fx);
  b.c00 = __builtin_shufflevector(y0, y0, 0, 1, 2, 3);
  b.c01 = __builtin_shufflevector(y0, y0, 4, 5, 6, 7);
  b.c10 = __builtin_shufflevector(y1, y1, 0, 1, 2, 3);
  b.c11 = __builtin_shufflevector(y1, y1, 4, 5, 6, 7);
  // yz_lerps: c0 = c00 + (c10 - c00) * fy, c1 = c01 + (c11 - c01) * fy, then along z.
  const V8f fy = __builtin_shufflevector(b.f[1], b.f[1], 0, 1, 2, 3, 0, 1, 2, 3);
  const V8f c = y0 + (y1 - y0) * fy;
  const V4f c0 = __builtin_shufflevector(c, c, 0, 1, 2, 3);
  const V4f c1 = __builtin_shufflevector(c, c, 4, 5, 6, 7);
  b.value = c0 + (c1 - c0) * b.f[2];
  // bin_of: static_cast<int>(v * top + 0.5f) truncates as CVTTPS2DQ does; std::clamp(i, 0, top)
  // is `i < 0 ? 0 : (top < i ? top : i)`.
  const float top = static_cast<float>(top_bin);
  const V4i i = __builtin_convertvector(b.value * top + 0.5f, V4i);
  const V4i zero = {};
  const V4i hi = {top_bin, top_bin, top_bin, top_bin};
  const V4i m = i < zero ? zero : i;
  b.bin = hi < m ? hi : m;
}

// Sample k0 + j of the batch as lane_sample gives it (lane 3, the unused axis, is zero there too).
[[gnu::always_inline]] inline LaneSample batch_sample(const SampleBatch& b, int j) {
  LaneSample s;
  s.r.offset = V4i{b.offset[0][j], b.offset[1][j], b.offset[2][j], 0};
  s.r.f = V4f{b.f[0][j], b.f[1][j], b.f[2][j], 0.0f};
  s.rows = V4f{b.c00[j], b.c01[j], b.c10[j], b.c11[j]};
  s.value = b.value[j];
  return s;
}

// The macro-cell walk's ray parameters in the lanes (lane a: axis a, lane 3 closed): where the ray
// leaves a cell, for the empty-cell skip and for VolumeRenderer::cell_end, each axis's division
// in one vector division. Per axis the operands are the scalar walk's; the scalar takes the
// minimum over the axes in axis order and this one over lanes 0, 1, 2, which gives the same
// value (the candidates are never NaN: an axis the ray does not move along is left out; only the
// sign of a zero could differ, and t is only compared).
struct CellWalk {
  V4d ou = {}, du = {};  // the ray in voxel index units
  V4i face = {};         // 1 where the ray moves up the axis (it leaves by the upper face), else 0
  V4d margin = {};       // cell_end's margin: -kMargin moving up, +kMargin moving down
  V4l up = {}, down = {};  // du > 0, du < 0 (all ones or zero), lanes 0-2; lane 3 zero
  V4i last_cell = {};      // the largest macro cell per axis
  int cell_size = 0;       // voxels per cell along each axis
};

inline CellWalk cell_walk(V4d ou, V4d du, V4i last_cell, int cell_size, double margin) {
  CellWalk w;
  w.ou = ou;
  w.du = du;
  w.last_cell = last_cell;
  w.cell_size = cell_size;
  for (int a = 0; a < 3; ++a) {
    w.up[a] = du[a] > 0 ? -1 : 0;
    w.down[a] = du[a] < 0 ? -1 : 0;
    w.face[a] = du[a] > 0 ? 1 : 0;
    w.margin[a] = du[a] > 0 ? -margin : margin;
  }
  return w;
}

// std::min(std::min(inf, v0), v1), v2) as the scalar walk takes it, `x < m ? x : m`.
[[gnu::always_inline]] inline double min3(V4d v) {
  double m = v[0];
  m = v[1] < m ? v[1] : m;
  m = v[2] < m ? v[2] : m;
  return m;
}

// The empty-cell skip's t_exit: min over the axes the ray moves along of
// ((c + face) * kCell - ou) / du.
[[gnu::always_inline]] inline double cell_exit(const CellWalk& w, V4i cell) {
  const V4d t = (to_doubles((cell + w.face) * w.cell_size) - w.ou) / w.du;
  const double inf = __builtin_inf();
  const V4d none = {inf, inf, inf, inf};
  return min3((w.up | w.down) ? t : none);
}

// VolumeRenderer::cell_end: min over the axes where the cell has a next one in the ray's direction
// of ((c + 1) * kCell - kMargin - ou) / du moving up, (c * kCell + kMargin - ou) / du moving
// down (x - kMargin is x + -kMargin, exactly).
[[gnu::always_inline]] inline double cell_end(const CellWalk& w, V4i cell) {
  const V4i zero = {};
  const V4l open = (w.up & __builtin_convertvector(cell < w.last_cell, V4l)) |
                   (w.down & __builtin_convertvector(cell > zero, V4l));
  const V4d t = ((to_doubles((cell + w.face) * w.cell_size) + w.margin) - w.ou) / w.du;
  const double inf = __builtin_inf();
  const V4d none = {inf, inf, inf, inf};
  return min3(open ? t : none);
}

// VolumeRenderer::gradient_shared's gradient in voxel units, gu[a] = 0.5 * (the sample one voxel
// up axis a - the one down), where no axis is clamped (the rows it shares with the center are
// one voxel away); false elsewhere, where the renderer reads the plain way.
template <bool kUnitX>
[[gnu::always_inline]] inline bool gradient_units(const Grid& g, V4d u, const LaneSample& s,
                                                  double (&gu)[3]) {
  const Reads& c = s.r;
  const Reads p = axis_reads(g, u + 1.0), m = axis_reads(g, u - 1.0);
  if (!(p.offset[1] == c.offset[1] + g.next[1] && m.offset[1] == c.offset[1] - g.next[1] &&
        p.offset[2] == c.offset[2] + g.next[2] && m.offset[2] == c.offset[2] - g.next[2])) {
    return false;
  }
  const float* v = corner(g, c);
  const int64_t dx = g.dx, dy = g.dy, dz = g.dz;
  // The y and z neighbours' lerps along y (gradient_shared's yz_lerps, first level), lanes
  // ty_p.c0, ty_p.c1, ty_m.c0, ty_m.c1, tz_p.c0, tz_p.c1, tz_m.c0, tz_m.c1: a + (b - a) * f of
  // rows lerped along x by the center's fraction (the center's own rows read again, the same
  // floats).
  // Rows (set_gradient_rows): A {dy, dz + dy, -dy, dz - dy, dz, 2 dz, -dz, 0}, B {2 dy,
  // 2 dy + dz, 0, dz, dz + dy, 2 dz + dy, dy - dz, dy}.
  const V8f fx = broadcast8(c.f[0]);
  const V8f a = lerp8<kUnitX>(v, dx, g.grad_a, fx), b = lerp8<kUnitX>(v, dx, g.grad_b, fx);
  const V8f fy = {p.f[1], p.f[1], m.f[1], m.f[1], c.f[1], c.f[1], c.f[1], c.f[1]};
  const V8f l1 = a + (b - a) * fy;
  // The x neighbours' rows (trilinear(xp, y, z), trilinear(xm, y, z)), lanes xp.c00, xp.c01,
  // xm.c00, xm.c01, then c10 and c11 of each, and their lerps along y.
  const int64_t xp = int64_t{p.offset[0]} - c.offset[0], xm = int64_t{m.offset[0]} - c.offset[0];
  const int64_t rx[8] = {xp, xp + dz, xm, xm + dz, xp + dy, xp + dz + dy, xm + dy, xm + dz + dy};
  const V8f fxs = {p.f[0], p.f[0], m.f[0], m.f[0], p.f[0], p.f[0], m.f[0], m.f[0]};
  const V8f x8 = lerp8<kUnitX>(v, dx, rx, fxs);
  const V4f xlo = __builtin_shufflevector(x8, x8, 0, 1, 2, 3);
  const V4f xhi = __builtin_shufflevector(x8, x8, 4, 5, 6, 7);
  const V4f l2 = xlo + (xhi - xlo) * c.f[1];
  // The lerps along z, lanes ty_p, ty_m, tz_p, tz_m, xp, xm (twice).
  const V8f l2x = __builtin_shufflevector(l2, l2, 0, 1, 2, 3, 0, 1, 2, 3);
  const V8f e = __builtin_shufflevector(l1, l2x, 0, 2, 4, 6, 8, 10, 8, 10);
  const V8f o = __builtin_shufflevector(l1, l2x, 1, 3, 5, 7, 9, 11, 9, 11);
  const V8f fz = {c.f[2], c.f[2], p.f[2], m.f[2], c.f[2], c.f[2], c.f[2], c.f[2]};
  const V8f t = e + (o - e) * fz;
  // 0.5 * (float difference), in double: x, y, z.
  const V4f up = __builtin_shufflevector(t, t, 4, 0, 2, 4);
  const V4f down = __builtin_shufflevector(t, t, 5, 1, 3, 5);
  const V4d d = __builtin_convertvector(up - down, V4d) * 0.5;
  gu[0] = d[0];
  gu[1] = d[1];
  gu[2] = d[2];
  return true;
}

}  // namespace ibrac::march_lanes

#pragma GCC diagnostic pop
