#include "volume/volume_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/blocked_range3d.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "base/check.h"
#include "volume/march_lanes.h"

// The lanes' vectors are passed only to inlined functions: the calling convention that differs
// with and without AVX never applies (march_lanes.h).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace ibrac {

namespace {

constexpr int kBins = SegmentTable::kBins;

// Blinn-Phong constants. The light is fixed in the world, mostly overhead (+y), a little to the
// left (-x) and front (+z), so that an orbit around the vertical axis sees every side lit
// alike. Not a headlight: a light that turns with the camera changes every pixel's shade with
// every view, which the image-based renderer cannot predict (on brainsmall.den a headlight
// cost 1.2 dB of PSNR on the same path; docs/results.md).
constexpr double kLightRight = -0.35, kLightUp = 0.45;  // world x and z components of the light
constexpr float kAmbient = 0.28f, kDiffuse = 0.72f, kSpecular = 0.3f;
// Gradient magnitude (value change per kTfReferenceLength) at which shading is fully applied;
// weaker gradients (homogeneous tissue, noise) fade towards the unshaded color, since their
// direction means nothing.
constexpr float kShadeGradient = 0.015f;

inline int bin_of(float v) {
  const int i = static_cast<int>(v * static_cast<float>(kBins - 1) + 0.5f);
  return std::clamp(i, 0, kBins - 1);
}

// std::clamp(v, 0.0, hi), the same value for every v (NaN and -0.0 too): std::max(v, 0.0)
// then std::min(.., hi), which the compiler left as two compares and branches (a fifth of
// R_M's instructions in the march's axis reads, callgrind, session 10). MAXSD returns its
// second operand unless the first is greater, MINSD unless the first is less: exactly
// std::max's `v < 0 ? 0 : v` and std::min's `hi < m ? hi : m`.
inline double clamp_to_index_range(double v, double hi) {
#if defined(__SSE2__)
  const __m128d m = _mm_max_sd(_mm_setzero_pd(), _mm_set_sd(v));
  return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(hi), m));
#else
  return std::clamp(v, 0.0, hi);
#endif
}

// cell_end()'s margin against rounding (there).
constexpr double kCellEndMargin = 1e-6;

// How far beyond a macro cell, in voxels, the reads of the segments it lets the march skip reach:
// what scan_cell_bins() takes the value range over. A skipped segment's end sample lies in the
// cell, [c * kCell, (c + 1) * kCell) on each axis, or rounding (some 1e-12 index units) past the
// face it leaves by; its read, at floor(u - 0.5) and one up, meets voxels c * kCell - 1 ..
// (c + 1) * kCell. Its front sample lies at most s = step_voxels index units away on every axis
// (the step is measured in voxels of the finest axis), plus rounding, so its read meets voxels
// from floor(c * kCell - s - 0.5 - rounding) >= c * kCell - floor(s + 0.5) - 1 up to
// floor((c + 1) * kCell + s - 0.5 + rounding) + 1 <= (c + 1) * kCell + floor(s + 0.5): a margin
// of floor(s + 0.5) + 1 voxels either side (the 1e-6 keeps a step just short of a whole number
// and a half on the safe side). At the default step 0.5 this is 2, where session 12's
// ceil(s) + 2 = 3 left about a sixth fewer samples to skip on builtin:volume.
int cell_margin(double step_voxels) {
  return static_cast<int>(std::floor(step_voxels + 0.5 + 1e-6)) + 1;
}

inline uint8_t to_byte(float v) {
  const float c = std::clamp(v, 0.0f, 1.0f);
  return static_cast<uint8_t>(c * 255.0f + 0.5f);
}

}  // namespace

StatusOr<std::shared_ptr<const VolumeRenderer>> VolumeRenderer::create(
    std::shared_ptr<const VolumeData> data, TransferFunction tf, const VolumeSettings& settings,
    Rgb8 background) {
  return create_sharing(std::move(data), std::move(tf), settings, background, nullptr);
}

StatusOr<std::shared_ptr<const VolumeRenderer>> VolumeRenderer::create_sharing(
    std::shared_ptr<const VolumeData> data, TransferFunction tf, const VolumeSettings& settings,
    Rgb8 background, std::shared_ptr<const std::vector<CellBins>> cell_bins) {
  IBRAC_CHECK(data != nullptr);
  const VolumeGrid& g = data->grid;
  if (!(settings.step_voxels >= 0.01 && settings.step_voxels <= 16)) {
    return invalid_argument("volume step " + std::to_string(settings.step_voxels) +
                            " voxels is outside [0.01, 16]");
  }
  if (!(settings.depth_opacity > 0 && settings.depth_opacity <= 1)) {
    return invalid_argument("depth opacity " + std::to_string(settings.depth_opacity) +
                            " is outside (0, 1]");
  }
  if (!(settings.termination_opacity > 0 && settings.termination_opacity <= 1)) {
    return invalid_argument("termination opacity " + std::to_string(settings.termination_opacity) +
                            " is outside (0, 1]");
  }
  if (tf.points().empty()) return invalid_argument("transfer function has no points");
  IBRAC_RETURN_IF_ERROR(check_clip(settings.clip).with_context("clip"));
  int64_t count = 1;
  for (int i = 0; i < 3; ++i) {
    if (g.dims[i] <= 0) return invalid_argument("volume grid has a size <= 0");
    count *= g.dims[i];
    if (!(g.spacing[i] > 0) || !std::isfinite(g.spacing[i])) {
      return invalid_argument("volume grid spacing must be positive and finite");
    }
  }
  if (static_cast<int64_t>(g.values.size()) != count) {
    return invalid_argument("volume grid holds " + std::to_string(g.values.size()) +
                            " values, its dims need " + std::to_string(count));
  }
  // The file's orientation, then the --up rotation on top of it (base/up_axis.h).
  VolumeOrientation o;
  {
    const AxisRotation up = rotation(settings.up);
    for (int w = 0; w < 3; ++w) {
      o.axis[w] = data->orientation.axis[up.source[w]];
      o.flip[w] = data->orientation.flip[up.source[w]] != (up.sign[w] < 0);
    }
  }
  {
    bool seen[3] = {false, false, false};
    for (int w = 0; w < 3; ++w) {
      if (o.axis[w] < 0 || o.axis[w] > 2 || seen[o.axis[w]]) {
        return invalid_argument("volume orientation is not a permutation of the axes");
      }
      seen[o.axis[w]] = true;
    }
  }

  auto r = std::shared_ptr<VolumeRenderer>(new VolumeRenderer());
  r->data_ = std::move(data);
  r->voxels_ = r->data_->grid.values.data();
  r->tf_ = std::move(tf);
  r->settings_ = settings;
  r->background_ = background;
  for (int a = 0; a < 3; ++a) r->n_[a] = g.dims[a];
  r->stride_[0] = 1;
  r->stride_[1] = g.dims[0];
  r->stride_[2] = int64_t{g.dims[0]} * g.dims[1];
  for (int a = 0; a < 3; ++a) {
    r->next_[a] = g.dims[a] > 1 ? r->stride_[a] : 0;
    r->last_cell_index_[a] = std::max(g.dims[a] - 2, 0);
    r->index_hi_[a] = static_cast<double>(g.dims[a] - 1);
  }
  // World box: dims * spacing, scaled so that the largest side is 2, centered at the origin.
  double extent[3], largest = 0;
  for (int w = 0; w < 3; ++w) {
    r->axis_[w] = o.axis[w];
    r->flip_[w] = o.flip[w];
    extent[w] = g.dims[o.axis[w]] * g.spacing[o.axis[w]];
    largest = std::max(largest, extent[w]);
  }
  r->voxel_world_ = std::numeric_limits<double>::infinity();
  for (int w = 0; w < 3; ++w) {
    extent[w] *= 2.0 / largest;
    r->scale_[w] = g.dims[o.axis[w]] / extent[w];
    r->voxel_world_ = std::min(r->voxel_world_, 1.0 / r->scale_[w]);
  }
  r->box_.lo = Vec3(-0.5 * extent[0], -0.5 * extent[1], -0.5 * extent[2]);
  r->box_.hi = Vec3(0.5 * extent[0], 0.5 * extent[1], 0.5 * extent[2]);
  r->step_world_ = settings.step_voxels * r->voxel_world_;
  r->clip_ = ClipRegion(settings.clip, r->box_);

  // The SSE2 lanes are slower than the scalar march (bench/volume_tf_bench.cpp, march/*: 2.3x
  // the time on builtin:volume, the vectors of four doubles split in two and the shuffles
  // emulated), so only AVX2 takes the lanes.
  r->kernel_ = r->march_kernel_available(MarchKernel::kLanesAvx2) ? MarchKernel::kLanesAvx2
                                                                  : MarchKernel::kScalar;
  r->table_ = SegmentTable::shared(r->tf_, r->step_world_);
  r->cell_bins_ = std::move(cell_bins);
  r->build_macro_cells();
  return std::shared_ptr<const VolumeRenderer>(std::move(r));
}

// The cells' value ranges depend on the data and the step, not on the transfer function or
// the clip, so the renderers made from this one reuse them.
StatusOr<std::shared_ptr<const VolumeRenderer>> VolumeRenderer::with_transfer_function(
    TransferFunction tf) const {
  return create_sharing(data_, std::move(tf), settings_, background_, cell_bins_);
}

StatusOr<std::shared_ptr<const ModelRenderer>> VolumeRenderer::with_clip(
    const ClipSettings& clip) const {
  VolumeSettings settings = settings_;
  settings.clip = clip;
  IBRAC_ASSIGN_OR_RETURN(std::shared_ptr<const VolumeRenderer> r,
                         create_sharing(data_, tf_, settings, background_, cell_bins_));
  return std::shared_ptr<const ModelRenderer>(std::move(r));
}

double VolumeRenderer::sample_alpha(double a) const {
  if (a <= 0) return 0;
  if (a >= 1) return 1;
  // Opacity correction: a layer of kTfReferenceLength has opacity a, so one of step_world_
  // has 1 - (1 - a)^(step / reference), the Beer-Lambert law in discrete form.
  return 1.0 - std::pow(1.0 - a, step_world_ / kTfReferenceLength);
}

// Each cell's range read voxel by voxel: the plain twin of scan_cell_bins (a test compares them).
std::shared_ptr<const std::vector<VolumeRenderer::CellBins>> VolumeRenderer::scan_cell_bins_plain()
    const {
  auto bins = std::make_shared<std::vector<CellBins>>(static_cast<size_t>(cells_[0]) * cells_[1] *
                                                      cells_[2]);
  const int margin = cell_margin(settings_.step_voxels);
  tbb::parallel_for(
      tbb::blocked_range3d<int>(0, cells_[2], 0, cells_[1], 0, cells_[0]),
      [&](const tbb::blocked_range3d<int>& br) {
        for (int cz = br.pages().begin(); cz != br.pages().end(); ++cz) {
          for (int cy = br.rows().begin(); cy != br.rows().end(); ++cy) {
            for (int cx = br.cols().begin(); cx != br.cols().end(); ++cx) {
              const int c[3] = {cx, cy, cz};
              int lo[3], hi[3];
              for (int a = 0; a < 3; ++a) {
                lo[a] = std::max(0, c[a] * kCell - margin);
                hi[a] = std::min(n_[a] - 1, (c[a] + 1) * kCell - 1 + margin);
              }
              float vmin = 1, vmax = 0;
              for (int z = lo[2]; z <= hi[2]; ++z) {
                for (int y = lo[1]; y <= hi[1]; ++y) {
                  const float* row = voxels_ + z * stride_[2] + y * stride_[1];
                  for (int x = lo[0]; x <= hi[0]; ++x) {
                    vmin = std::min(vmin, row[x]);
                    vmax = std::max(vmax, row[x]);
                  }
                }
              }
              // One bin of margin either side absorbs float rounding in the lerps.
              const size_t idx = (static_cast<size_t>(cz) * cells_[1] + cy) * cells_[0] + cx;
              (*bins)[idx].lo = static_cast<uint8_t>(std::max(0, bin_of(vmin) - 1));
              (*bins)[idx].hi = static_cast<uint8_t>(std::min(kBins - 1, bin_of(vmax) + 1));
            }
          }
        }
      });
  return bins;
}

// The same minimum and maximum over each cell's box as scan_cell_bins_plain, taken one axis at a
// time: over x for every row of voxels, then over y of those, then over z. With 8^3 cells and a
// margin of 2 the plain scan reads each voxel 3.4 times, this one 1.5 times, then combines far
// fewer partial ranges, at the price of two passing arrays (on ch2.nii.gz 7 and 1 MB). min and
// max are exact, so the grouping changes no value but the sign of a zero, which bin_of maps to the
// same bin (and both ignore NaN voxels alike: std::min keeps its first operand).
std::shared_ptr<const std::vector<VolumeRenderer::CellBins>> VolumeRenderer::scan_cell_bins()
    const {
  const int margin = cell_margin(settings_.step_voxels);
  const int cx_n = cells_[0], cy_n = cells_[1], cz_n = cells_[2];
  const int ny = n_[1], nz = n_[2];
  // The voxel range [lo, hi] of cell c on axis a, as scan_cell_bins_plain takes it.
  const auto range = [&](int a, int c, int* lo, int* hi) {
    *lo = std::max(0, c * kCell - margin);
    *hi = std::min(n_[a] - 1, (c + 1) * kCell - 1 + margin);
  };
  struct MinMax {
    float lo = 1, hi = 0;  // scan_cell_bins_plain's starting values
  };
  const auto take = [](MinMax* m, const MinMax& v) {
    m->lo = std::min(m->lo, v.lo);
    m->hi = std::max(m->hi, v.hi);
  };
  // Over x: rows[(z * ny + y) * cx_n + cx].
  std::vector<MinMax> rows(static_cast<size_t>(nz) * ny * cx_n);
  tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& br) {
    for (int z = br.begin(); z != br.end(); ++z) {
      for (int y = 0; y < ny; ++y) {
        const float* row = voxels_ + z * stride_[2] + y * stride_[1];
        MinMax* out = &rows[(static_cast<size_t>(z) * ny + y) * cx_n];
        for (int cx = 0; cx < cx_n; ++cx) {
          int lo, hi;
          range(0, cx, &lo, &hi);
          MinMax m;
          for (int x = lo; x <= hi; ++x) take(&m, {row[x], row[x]});
          out[cx] = m;
        }
      }
    }
  });
  // Over y: planes[(z * cy_n + cy) * cx_n + cx].
  std::vector<MinMax> planes(static_cast<size_t>(nz) * cy_n * cx_n);
  tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& br) {
    for (int z = br.begin(); z != br.end(); ++z) {
      for (int cy = 0; cy < cy_n; ++cy) {
        int lo, hi;
        range(1, cy, &lo, &hi);
        MinMax* out = &planes[(static_cast<size_t>(z) * cy_n + cy) * cx_n];
        for (int y = lo; y <= hi; ++y) {
          const MinMax* in = &rows[(static_cast<size_t>(z) * ny + y) * cx_n];
          for (int cx = 0; cx < cx_n; ++cx) take(&out[cx], in[cx]);
        }
      }
    }
  });
  // Over z, and the bins as scan_cell_bins_plain gives them.
  auto bins = std::make_shared<std::vector<CellBins>>(static_cast<size_t>(cz_n) * cy_n * cx_n);
  tbb::parallel_for(tbb::blocked_range<int>(0, cz_n), [&](const tbb::blocked_range<int>& br) {
    std::vector<MinMax> cell(cx_n);
    for (int cz = br.begin(); cz != br.end(); ++cz) {
      int lo, hi;
      range(2, cz, &lo, &hi);
      for (int cy = 0; cy < cy_n; ++cy) {
        std::fill(cell.begin(), cell.end(), MinMax{});
        for (int z = lo; z <= hi; ++z) {
          const MinMax* in = &planes[(static_cast<size_t>(z) * cy_n + cy) * cx_n];
          for (int cx = 0; cx < cx_n; ++cx) take(&cell[cx], in[cx]);
        }
        for (int cx = 0; cx < cx_n; ++cx) {
          const size_t idx = (static_cast<size_t>(cz) * cy_n + cy) * cx_n + cx;
          (*bins)[idx].lo = static_cast<uint8_t>(std::max(0, bin_of(cell[cx].lo) - 1));
          (*bins)[idx].hi = static_cast<uint8_t>(std::min(kBins - 1, bin_of(cell[cx].hi) + 1));
        }
      }
    }
  });
  return bins;
}

bool VolumeRenderer::cell_scan_agrees() const {
  const auto a = scan_cell_bins(), b = scan_cell_bins_plain();
  if (a->size() != b->size()) return false;
  for (size_t i = 0; i < a->size(); ++i) {
    if ((*a)[i].lo != (*b)[i].lo || (*a)[i].hi != (*b)[i].hi) return false;
  }
  return true;
}

void VolumeRenderer::build_macro_cells() {
  constexpr int kFine = SegmentTable::kFine;
  // Prefix counts of non-zero extinction, to ask "is any fine entry in [i0, i1] non-zero?".
  const std::vector<double>& extinction = table_->extinction();
  std::vector<int> nonzero(kFine + 1, 0);
  for (int i = 0; i < kFine; ++i) nonzero[i + 1] = nonzero[i] + (extinction[i] > 0 ? 1 : 0);
  for (int a = 0; a < 3; ++a) cells_[a] = (n_[a] + kCell - 1) / kCell;
  const size_t count = static_cast<size_t>(cells_[0]) * cells_[1] * cells_[2];
  if (!cell_bins_) cell_bins_ = scan_cell_bins();
  IBRAC_CHECK(cell_bins_->size() == count);
  empty_.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const int f0 = SegmentTable::fine_of((*cell_bins_)[i].lo);
    const int f1 = SegmentTable::fine_of((*cell_bins_)[i].hi);
    empty_[i] = nonzero[f1 + 1] - nonzero[f0] == 0 ? 1 : 0;
  }
}

double VolumeRenderer::empty_cell_fraction() const {
  if (empty_.empty()) return 0;
  size_t n = 0;
  for (uint8_t e : empty_) n += e;
  return static_cast<double>(n) / static_cast<double>(empty_.size());
}

inline float VolumeRenderer::sample(double ux, double uy, double uz) const {
  // Voxel centers sit at index + 0.5; outside the centers the edge value is held.
  const double p[3] = {ux - 0.5, uy - 0.5, uz - 0.5};
  int i[3];
  float f[3];
  for (int a = 0; a < 3; ++a) {
    const double c = std::clamp(p[a], 0.0, static_cast<double>(n_[a] - 1));
    i[a] = std::min(static_cast<int>(c), last_cell_index_[a]);
    f[a] = static_cast<float>(c - i[a]);
  }
  const float* v = voxels_ + i[0] + i[1] * stride_[1] + i[2] * stride_[2];
  const int64_t dx = next_[0], dy = next_[1], dz = next_[2];
  const float c00 = v[0] + (v[dx] - v[0]) * f[0];
  const float c10 = v[dy] + (v[dy + dx] - v[dy]) * f[0];
  const float c01 = v[dz] + (v[dz + dx] - v[dz]) * f[0];
  const float c11 = v[dz + dy] + (v[dz + dy + dx] - v[dz + dy]) * f[0];
  const float c0 = c00 + (c10 - c00) * f[1];
  const float c1 = c01 + (c11 - c01) * f[1];
  return c0 + (c1 - c0) * f[2];
}

inline Vec3 VolumeRenderer::gradient(double ux, double uy, double uz) const {
  const double gu[3] = {
      0.5 * (sample(ux + 1, uy, uz) - sample(ux - 1, uy, uz)),
      0.5 * (sample(ux, uy + 1, uz) - sample(ux, uy - 1, uz)),
      0.5 * (sample(ux, uy, uz + 1) - sample(ux, uy, uz - 1)),
  };
  double gw[3];
  for (int w = 0; w < 3; ++w) {
    const double v = gu[axis_[w]] * scale_[w];
    gw[w] = flip_[w] ? -v : v;
  }
  return {gw[0], gw[1], gw[2]};
}

inline VolumeRenderer::AxisRead VolumeRenderer::axis_read(double u, int a) const {
  // As sample() computes each axis: the voxel centers sit at index + 0.5, the edge is held.
  const double c = clamp_to_index_range(u - 0.5, index_hi_[a]);
  const int i = std::min(static_cast<int>(c), last_cell_index_[a]);
  return {i * stride_[a], static_cast<float>(c - i)};
}

inline VolumeRenderer::RowLerps VolumeRenderer::row_lerps(const AxisRead& x, const AxisRead& y,
                                                          const AxisRead& z) const {
  // sample()'s lerps along x, in its order.
  const float* v = voxels_ + x.offset + y.offset + z.offset;
  const int64_t dx = next_[0], dy = next_[1], dz = next_[2];
  return {v[0] + (v[dx] - v[0]) * x.f, v[dy] + (v[dy + dx] - v[dy]) * x.f,
          v[dz] + (v[dz + dx] - v[dz]) * x.f, v[dz + dy] + (v[dz + dy + dx] - v[dz + dy]) * x.f};
}

inline float VolumeRenderer::yz_lerps(const RowLerps& r, float fy, float fz) {
  // sample()'s lerps along y, then z.
  const float c0 = r.c00 + (r.c10 - r.c00) * fy;
  const float c1 = r.c01 + (r.c11 - r.c01) * fy;
  return c0 + (c1 - c0) * fz;
}

inline float VolumeRenderer::trilinear(const AxisRead& x, const AxisRead& y,
                                       const AxisRead& z) const {
  return yz_lerps(row_lerps(x, y, z), y.f, z.f);
}

inline Vec3 VolumeRenderer::gradient_shared(double ux, double uy, double uz, const AxisRead& x,
                                            const AxisRead& y, const AxisRead& z,
                                            const RowLerps& center) const {
  // gradient()'s six samples: each moves one axis by a voxel, the other two are (x, y, z).
  const AxisRead xp = axis_read(ux + 1, 0), xm = axis_read(ux - 1, 0);
  const AxisRead yp = axis_read(uy + 1, 1), ym = axis_read(uy - 1, 1);
  const AxisRead zp = axis_read(uz + 1, 2), zm = axis_read(uz - 1, 2);
  const int64_t dy = next_[1], dz = next_[2];
  float ty_p, ty_m, tz_p, tz_m;
  if (yp.offset == y.offset + dy && ym.offset == y.offset - dy && zp.offset == z.offset + dz &&
      zm.offset == z.offset - dz) {
    // Inside the clamped edges, the four y and z neighbours read rows along x one voxel from the
    // center's: eight of their sixteen x-lerps are the center's own (the same voxels, the same
    // fraction x.f, so the same floats), and only the eight rows outside it are read.
    const float* v = voxels_ + x.offset + y.offset + z.offset;
    const int64_t dx = next_[0];
    const float f = x.f;
    const float ym0 = lerp_row(v - dy, dx, f), ym1 = lerp_row(v + dz - dy, dx, f);
    const float yp0 = lerp_row(v + 2 * dy, dx, f), yp1 = lerp_row(v + 2 * dy + dz, dx, f);
    const float zm0 = lerp_row(v - dz, dx, f), zm1 = lerp_row(v + dy - dz, dx, f);
    const float zp0 = lerp_row(v + 2 * dz, dx, f), zp1 = lerp_row(v + 2 * dz + dy, dx, f);
    ty_p = yz_lerps({center.c10, yp0, center.c11, yp1}, yp.f, z.f);
    ty_m = yz_lerps({ym0, center.c00, ym1, center.c01}, ym.f, z.f);
    tz_p = yz_lerps({center.c01, center.c11, zp0, zp1}, y.f, zp.f);
    tz_m = yz_lerps({zm0, zm1, center.c00, center.c10}, y.f, zm.f);
  } else {
    ty_p = trilinear(x, yp, z);
    ty_m = trilinear(x, ym, z);
    tz_p = trilinear(x, y, zp);
    tz_m = trilinear(x, y, zm);
  }
  const double gu[3] = {
      0.5 * (trilinear(xp, y, z) - trilinear(xm, y, z)),
      0.5 * (ty_p - ty_m),
      0.5 * (tz_p - tz_m),
  };
  return world_gradient(gu);
}

inline Vec3 VolumeRenderer::world_gradient(const double (&gu)[3]) const {
  double gw[3];
  for (int w = 0; w < 3; ++w) {
    const double v = gu[axis_[w]] * scale_[w];
    gw[w] = flip_[w] ? -v : v;
  }
  return {gw[0], gw[1], gw[2]};
}

double VolumeRenderer::cell_end(int cx, int cy, int cz, const double (&ou)[3],
                                const double (&du)[3]) const {
  // On each axis the cell's index range, [c * kCell, (c + 1) * kCell) (open-ended at the
  // volume's first and last cells, where the index is clamped), less kCellEndMargin: the rounding
  // of ou + t * du is some 1e-13 index units, and a sample that stops short of the boundary by less
  // than the margin is only looked up again.
  const int c[3] = {cx, cy, cz};
  double t_end = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (du[a] > 0 && c[a] < cells_[a] - 1) {
      t_end = std::min(t_end, ((c[a] + 1) * kCell - kCellEndMargin - ou[a]) / du[a]);
    } else if (du[a] < 0 && c[a] > 0) {
      t_end = std::min(t_end, (c[a] * kCell + kCellEndMargin - ou[a]) / du[a]);
    }
  }
  return t_end;
}

bool VolumeRenderer::shared_reads_agree(double ux, double uy, double uz) const {
  const AxisRead x = axis_read(ux, 0), y = axis_read(uy, 1), z = axis_read(uz, 2);
  const RowLerps center = row_lerps(x, y, z);
  const float a = sample(ux, uy, uz), b = yz_lerps(center, y.f, z.f);
  const Vec3 g = gradient(ux, uy, uz), h = gradient_shared(ux, uy, uz, x, y, z, center);
  const auto same = [](double p, double q) { return std::memcmp(&p, &q, sizeof p) == 0; };
  return std::memcmp(&a, &b, sizeof a) == 0 && same(g.x, h.x) && same(g.y, h.y) && same(g.z, h.z);
}

namespace {
bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}
}  // namespace

bool VolumeRenderer::batch_reads_agree(const double (&ou)[3], const double (&du)[3], int64_t k0,
                                       double dt) const {
  using namespace march_lanes;
  if (!march_kernel_available(MarchKernel::kLanes)) return true;
  // The lanes' grid and ray as march() sets them up.
  Grid g;
  g.voxels = voxels_;
  g.dx = next_[0];
  g.dy = next_[1];
  g.dz = next_[2];
  V4d ou4 = {}, du4 = {};
  for (int a = 0; a < 3; ++a) {
    g.hi[a] = index_hi_[a];
    g.last[a] = last_cell_index_[a];
    g.stride[a] = static_cast<int32_t>(stride_[a]);
    g.next[a] = static_cast<int32_t>(next_[a]);
    ou4[a] = ou[a];
    du4[a] = du[a];
  }
  SampleBatch b;
  if (n_[0] > 1) {
    sample_batch<true>(g, batch_ray(g, ou, du), k0, dt, kBins - 1, &b);
  } else {
    sample_batch<false>(g, batch_ray(g, ou, du), k0, dt, kBins - 1, &b);
  }
  bool agree = true;
  for (int j = 0; j < 4; ++j) {
    const double t = static_cast<double>(k0 + j) * dt;
    const float v = sample(ou[0] + t * du[0], ou[1] + t * du[1], ou[2] + t * du[2]);
    const LaneSample s =
        n_[0] > 1 ? lane_sample<true>(g, ou4 + t * du4) : lane_sample<false>(g, ou4 + t * du4);
    const LaneSample l = batch_sample(b, j);
    agree =
        agree && same_bits(v, b.value[j]) && bin_of(v) == b.bin[j] && same_bits(s.value, l.value);
    for (int a = 0; a < 4; ++a) {
      agree = agree && s.r.offset[a] == l.r.offset[a] && same_bits(s.r.f[a], l.r.f[a]) &&
              same_bits(s.rows[a], l.rows[a]);
    }
  }
  return agree;
}

bool VolumeRenderer::cell_walk_agrees(const double (&ou)[3], const double (&du)[3], int cx, int cy,
                                      int cz) const {
  using namespace march_lanes;
  // The scalar walk's t_exit, as march() takes it, and cell_end().
  const int c[3] = {cx, cy, cz};
  double t_exit = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (du[a] > 0 || du[a] < 0) {
      t_exit = std::min(t_exit, ((c[a] + (du[a] > 0 ? 1 : 0)) * kCell - ou[a]) / du[a]);
    }
  }
  const double t_end = cell_end(cx, cy, cz, ou, du);
  const V4d ou4 = {ou[0], ou[1], ou[2], 0}, du4 = {du[0], du[1], du[2], 0};
  const V4i last_cell = {cells_[0] - 1, cells_[1] - 1, cells_[2] - 1, 0};
  const CellWalk w = cell_walk(ou4, du4, last_cell, kCell, kCellEndMargin);
  const V4i cell = {cx, cy, cz, 0};
  // Compared as values: only the sign of a zero may differ, and the march only compares t.
  return march_lanes::cell_exit(w, cell) == t_exit && march_lanes::cell_end(w, cell) == t_end;
}

bool VolumeRenderer::march_kernel_available(MarchKernel k) const {
  const int64_t voxels = int64_t{n_[0]} * n_[1] * n_[2];
  switch (k) {
    case MarchKernel::kScalar:
      return true;
    case MarchKernel::kLanes:
      return voxels < (int64_t{1} << 31);
    case MarchKernel::kLanesAvx2:
#if defined(__x86_64__) && defined(__GNUC__)
      return voxels < (int64_t{1} << 31) && __builtin_cpu_supports("avx2");
#else
      return false;
#endif
  }
  return false;
}

VolumeTrace VolumeRenderer::trace(const Camera& camera, int x, int y) const {
  return trace_with(kernel_, camera, x, y);
}

VolumeTrace VolumeRenderer::trace_with(MarchKernel kernel, const Camera& camera, int x,
                                       int y) const {
  IBRAC_CHECK(march_kernel_available(kernel));
  switch (kernel) {
    case MarchKernel::kScalar:
      return march<false, false>(camera, x, y);
    case MarchKernel::kLanes:
      return n_[0] > 1 ? march<true, true>(camera, x, y) : march<true, false>(camera, x, y);
    case MarchKernel::kLanesAvx2:
      return march_lanes_avx2(camera, x, y);
  }
  return march<false, false>(camera, x, y);
}

// The lanes compiled for AVX2: flatten inlines the march and every read into this clone, so that
// GCC's vector extensions become 256-bit instructions. "avx2" does not enable FMA (and
// -ffp-contract=off forbids contraction anyway): the same IEEE operations in the same order.
#if defined(__x86_64__) && defined(__GNUC__)
[[gnu::target("avx2"), gnu::flatten]] VolumeTrace VolumeRenderer::march_lanes_avx2(
    const Camera& camera, int x, int y) const {
  return n_[0] > 1 ? march<true, true>(camera, x, y) : march<true, false>(camera, x, y);
}
#else
VolumeTrace VolumeRenderer::march_lanes_avx2(const Camera& camera, int x, int y) const {
  return n_[0] > 1 ? march<true, true>(camera, x, y) : march<true, false>(camera, x, y);
}
#endif

template <bool kLanes, bool kUnitX>
[[gnu::always_inline]] inline VolumeTrace VolumeRenderer::march(const Camera& camera, int x,
                                                                int y) const {
  VolumeTrace out;
  const Vec3 d = camera.pixel_ray(x, y);
  const Vec3& o = camera.position;
  // Cameras come from clients: a non-finite or absurdly distant one sees nothing, rather than
  // marching for ever or overflowing the sample index.
  const auto finite = [](const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  if (!finite(o) || !finite(d)) return out;
  double t_in = 0, t_out = 0;
  if (!clip_ray_to_box(box_, o, d, 0.0, std::numeric_limits<double>::infinity(), &t_in, &t_out)) {
    return out;
  }
  // The clip shortens the interval; the samples stay on the ray's own t-grid below, so a
  // clipped ray samples exactly where the unclipped one does.
  if (clip_.active() && !clip_.clip_ray(o, d, &t_in, &t_out)) return out;
  const double dlen = length(d);
  const double dt = step_world_ / dlen;
  if (!(dt > 0) || !std::isfinite(t_out) || !(t_out / dt < 1e15)) return out;
  // The t-grid t_k = k * dt depends on the ray alone; the first sample is the first t_k in the
  // box, the last the last one. The divisions round, so the guesses are corrected to the exact
  // set {k : t_k in [t_in, t_out]}.
  const auto t_of = [dt](int64_t i) { return static_cast<double>(i) * dt; };
  int64_t k = static_cast<int64_t>(std::ceil(t_in / dt));
  while (t_of(k) < t_in) ++k;
  while (t_of(k - 1) >= t_in) --k;
  int64_t k_end = static_cast<int64_t>(std::floor(t_out / dt));
  while (t_of(k_end) > t_out) --k_end;
  while (t_of(k_end + 1) <= t_out) ++k_end;
  if (k > k_end) return out;

  // The ray in voxel index coordinates (the box maps affinely, so t is unchanged).
  double ou[3], du[3];
  for (int w = 0; w < 3; ++w) {
    const int a = axis_[w];
    if (flip_[w]) {
      ou[a] = (box_.hi[w] - o[w]) * scale_[w];
      du[a] = -d[w] * scale_[w];
    } else {
      ou[a] = (o[w] - box_.lo[w]) * scale_[w];
      du[a] = d[w] * scale_[w];
    }
  }
  const bool shading = settings_.shading;
  Vec3 light, half;
  if (shading) {
    light = settings_.headlight
                ? normalize(camera.up * 0.45 + camera.right * kLightRight - camera.forward)
                : normalize(Vec3{kLightRight, 1.0, kLightUp});  // world space, see kLightRight
    half = normalize(light + d * (-1.0 / dlen));
  }
  const Vec3 view = d * (-1.0 / dlen);
  const bool skipping = settings_.empty_space_skipping;
  // The faces the ray leaves a macro cell by, fixed per ray: the axes it moves along, in axis
  // order (the order the exit's minimum takes them in), and on each the upper face (c + 1) going
  // up or the lower one (c + 0) going down; the same operands as testing du's sign per cell.
  int exit_axis[3] = {}, exit_face[3] = {};
  int exits = 0;
  for (int a = 0; a < 3; ++a) {
    if (du[a] > 0 || du[a] < 0) {
      exit_axis[exits] = a;
      exit_face[exits] = du[a] > 0 ? 1 : 0;
      ++exits;
    }
  }
  const float depth_level = static_cast<float>(settings_.depth_opacity);
  const float stop_level = static_cast<float>(settings_.termination_opacity);
  const float ref_over_world = static_cast<float>(kTfReferenceLength);
  const bool ramp = tf_.has_gradient_ramp();
  const float ramp_lo = static_cast<float>(tf_.gradient_lo());
  const float ramp_scale =
      ramp ? static_cast<float>(1.0 / (tf_.gradient_hi() - tf_.gradient_lo())) : 0.0f;

  // The lanes' grid and ray: lane a is axis a, lane 3 unused.
  using namespace march_lanes;
  Grid lanes;
  V4d ou4 = {}, du4 = {};
  V4i last_cell = {};  // the largest macro cell per axis, lane 3 zero
  if constexpr (kLanes) {
    lanes.voxels = voxels_;
    lanes.dx = next_[0];
    lanes.dy = next_[1];
    lanes.dz = next_[2];
    for (int a = 0; a < 3; ++a) {
      lanes.hi[a] = index_hi_[a];
      lanes.last[a] = last_cell_index_[a];
      lanes.stride[a] = static_cast<int32_t>(stride_[a]);
      lanes.next[a] = static_cast<int32_t>(next_[a]);
      last_cell[a] = cells_[a] - 1;
      ou4[a] = ou[a];
      du4[a] = du[a];
    }
    set_gradient_rows(&lanes);
  }
  const auto value_at = [&](int64_t i) {
    const double t = t_of(i);
    return sample(ou[0] + t * du[0], ou[1] + t * du[1], ou[2] + t * du[2]);
  };
  // The lanes read samples four at a time, k .. k + 3 of this ray (march_lanes.h SampleBatch); a
  // sample's reads depend on its k alone, so the batch serves whichever of them the march asks
  // for next, across cell look-ups and short skips. batch_k starts far enough below the first
  // sample (the front re-read asks for k - 1) that the first request misses.
  SampleBatch batch;
  BatchRay batch_ray_lanes;
  CellWalk walk;
  if constexpr (kLanes) {
    batch_ray_lanes = batch_ray(lanes, ou, du);
    walk = cell_walk(ou4, du4, last_cell, kCell, kCellEndMargin);
  }
  int64_t batch_k = k - 8;
  const auto batch_lane = [&](int64_t i) {
    if (static_cast<uint64_t>(i - batch_k) >= 4) {  // i outside [batch_k, batch_k + 4)
      sample_batch<kUnitX>(lanes, batch_ray_lanes, i, dt, kBins - 1, &batch);
      batch_k = i;
    }
    return static_cast<int>(i - batch_k);
  };

  const SegmentTable& table = *table_;
  float cr = 0, cg = 0, cb = 0, alpha = 0;
  int samples = 0, cell_lookups = 0;
  bool have_depth = false;
  bool have_front = false;  // front_bin holds the value bin of sample k - 1
  int front_bin = 0;
  // The samples before t_cell_end lie in the non-empty macro cell last looked up, so they need
  // no look-up: the cell test is made where a sample may have crossed into another cell.
  double t_cell_end = -std::numeric_limits<double>::infinity();
  while (k <= k_end) {
    if constexpr (kLanes) {
      // Most samples in non-empty cells add nothing (e.a <= 0: about seven in eight of the
      // server's possible hits on builtin:volume). This loop takes them with only what they
      // need: the cell test, the batch's bin and the table entry; where a sample needs more (a
      // look-up, or it adds something) it stops, and the body below takes that sample the whole
      // way, from its cell test on, as for every sample before.
      if (have_front) {
        // The body's look-up test, `skipping && !(t < t_cell_end)`, for finite t.
        const double t_stop = skipping ? t_cell_end : std::numeric_limits<double>::infinity();
        const SegmentTable::RowSlots rows = table.row_slots();
        while (k <= k_end) {
          if (!(t_of(k) < t_stop)) break;
          const int b = batch.bin[batch_lane(k)];
          if (!(table.row(rows, front_bin)[b].a <= 0)) break;
          ++samples;
          front_bin = b;
          ++k;
        }
        if (k > k_end) break;
      }
    }
    const double t = t_of(k);
    // The lanes' position is taken out of its vector only where a scalar needs it (the cell
    // look-up, the gradient at a clamped edge).
    V4d u = {};
    double ux = 0, uy = 0, uz = 0;
    if constexpr (kLanes) {
      u = ou4 + t * du4;
    } else {
      ux = ou[0] + t * du[0];
      uy = ou[1] + t * du[1];
      uz = ou[2] + t * du[2];
    }
    if (skipping && !(t < t_cell_end)) {
      ++cell_lookups;
      // Truncation, not floor: they differ only below 0, where both shift to a negative cell
      // that the clamp makes 0.
      int cx, cy, cz;
      V4i cell = {};
      if constexpr (kLanes) {
        // The same in the lanes: CVTTPD2DQ truncates as static_cast<int> does, and
        // std::clamp(i, 0, hi) is `hi < m ? hi : m` of `i < 0 ? 0 : i`.
        const V4i i = __builtin_convertvector(u, V4i) >> kCellShift;
        const V4i zero = {};
        const V4i m = i < zero ? zero : i;
        cell = last_cell < m ? last_cell : m;
        cx = cell[0];
        cy = cell[1];
        cz = cell[2];
      } else {
        cx = std::clamp(static_cast<int>(ux) >> kCellShift, 0, cells_[0] - 1);
        cy = std::clamp(static_cast<int>(uy) >> kCellShift, 0, cells_[1] - 1);
        cz = std::clamp(static_cast<int>(uz) >> kCellShift, 0, cells_[2] - 1);
      }
      if (empty_[(static_cast<size_t>(cz) * cells_[1] + cy) * cells_[0] + cx]) {
        // Leave the cell: the samples up to kn = floor(t_exit / dt) lie in it, or at most
        // rounding (some 1e-12 index units) past its exit face, where a trilinear read still
        // reads the voxels one inside the face does; cell_margin() covers their segments, so
        // they are skipped and the first sample past kn is looked up.
        double t_exit = std::numeric_limits<double>::infinity();
        if constexpr (kLanes) {
          t_exit = march_lanes::cell_exit(walk, cell);
        } else {
          const int c[3] = {cx, cy, cz};
          for (int j = 0; j < exits; ++j) {
            const int a = exit_axis[j];
            t_exit = std::min(t_exit, ((c[a] + exit_face[j]) * kCell - ou[a]) / du[a]);
          }
        }
        const double kn = std::floor(t_exit / dt);
        k = kn >= static_cast<double>(k + 1) ? static_cast<int64_t>(kn) + 1 : k + 1;
        have_front = false;
        continue;
      }
      if constexpr (kLanes) {
        t_cell_end = march_lanes::cell_end(walk, cell);
      } else {
        t_cell_end = cell_end(cx, cy, cz, ou, du);
      }
    }
    // The segment from sample k - 1 to sample k; after a skip (or at the first sample) the
    // front value is read again at t_{k-1}, exactly as the plain march computed it.
    if (!have_front) {
      if constexpr (kLanes) {
        const int j = batch_lane(k - 1);
        front_bin = batch.bin[j];
      } else {
        front_bin = bin_of(value_at(k - 1));
      }
      ++samples;
    }
    AxisRead rx, ry, rz;
    RowLerps center;
    int lane_j = 0;  // the sample's lane in the batch
    int back_bin;
    if constexpr (kLanes) {
      lane_j = batch_lane(k);
      back_bin = batch.bin[lane_j];
    } else {
      rx = axis_read(ux, 0);
      ry = axis_read(uy, 1);
      rz = axis_read(uz, 2);
      center = row_lerps(rx, ry, rz);
      back_bin = bin_of(yz_lerps(center, ry.f, rz.f));
    }
    ++samples;
    const SegmentTable::Entry& e = table.row(front_bin)[back_bin];
    front_bin = back_bin;
    have_front = true;
    ++k;
    if (e.a <= 0) continue;
    float sr = e.r, sg = e.g, sb = e.b, sa = e.a;
    if (shading || ramp) {
      Vec3 g;
      if constexpr (kLanes) {
        double gu[3];
        const LaneSample lane = batch_sample(batch, lane_j);
        if (gradient_units<kUnitX>(lanes, u, lane, gu)) {
          g = world_gradient(gu);
        } else {
          const AxisRead lx{lane.r.offset[0], lane.r.f[0]}, ly{lane.r.offset[1], lane.r.f[1]},
              lz{lane.r.offset[2], lane.r.f[2]};
          g = gradient_shared(u[0], u[1], u[2], lx, ly, lz,
                              {lane.rows[0], lane.rows[2], lane.rows[1], lane.rows[3]});
        }
      } else {
        g = gradient_shared(ux, uy, uz, rx, ry, rz, center);
      }
      const double gm = length(g);
      if (ramp) {
        // Boundary emphasis: opacity (and, premultiplied, color) scaled by the gradient ramp.
        const float f = std::clamp((static_cast<float>(gm) * ref_over_world - ramp_lo) * ramp_scale,
                                   0.0f, 1.0f);
        if (f <= 0) continue;
        sr *= f;
        sg *= f;
        sb *= f;
        sa *= f;
      }
      if (shading && gm > 0) {
        Vec3 n = g * (-1.0 / gm);  // from dense to less dense: the outward normal
        if (dot(n, view) < 0) n = n * -1.0;
        const float diffuse = static_cast<float>(std::max(0.0, dot(n, light)));
        float spec = static_cast<float>(std::max(0.0, dot(n, half)));
        for (int i = 0; i < 5; ++i) spec *= spec;  // exponent 32
        const float w = std::min(1.0f, static_cast<float>(gm) * ref_over_world / kShadeGradient);
        const float lit = kAmbient + kDiffuse * diffuse;
        const float hi = kSpecular * spec * sa;  // colors are premultiplied by opacity
        sr += w * (sr * lit + hi - sr);
        sg += w * (sg * lit + hi - sg);
        sb += w * (sb * lit + hi - sb);
      }
    }
    const float rest = 1.0f - alpha;
    cr += rest * sr;
    cg += rest * sg;
    cb += rest * sb;
    const float before = alpha;
    alpha += rest * sa;
    if (!have_depth && alpha >= depth_level) {
      // Opacity crossed the level between the previous grid point and this one.
      const double f = (depth_level - before) / (alpha - before);
      const double td = std::clamp(t - dt + f * dt, t_in, t);
      out.depth = static_cast<float>(td);
      have_depth = true;
    }
    if (alpha >= stop_level) break;
  }
  out.r = cr;
  out.g = cg;
  out.b = cb;
  out.alpha = alpha;
  out.samples = samples;
  out.cell_lookups = cell_lookups;
  return out;
}

RenderSample VolumeRenderer::render_pixel(const Camera& camera, int x, int y) const {
  const VolumeTrace t = trace(camera, x, y);
  const float rest = 1.0f - t.alpha;
  RenderSample s;
  s.color.r = to_byte(t.r + rest * (background_.r / 255.0f));
  s.color.g = to_byte(t.g + rest * (background_.g / 255.0f));
  s.color.b = to_byte(t.b + rest * (background_.b / 255.0f));
  s.depth = t.depth;
  return s;
}

std::string VolumeRenderer::describe() const {
  std::ostringstream s;
  const VolumeData& d = *data_;
  s << "volume " << n_[0] << "x" << n_[1] << "x" << n_[2] << " " << d.sample_type << " ("
    << d.format << "), tf=" << tf_.name() << ", step " << settings_.step_voxels
    << (settings_.shading ? ", shaded" : ", unshaded")
    << (settings_.empty_space_skipping ? ", skipping" : "") << ", ert "
    << settings_.termination_opacity;
  if (settings_.up != UpAxis::kPlusY) s << ", up " << up_axis_name(settings_.up);
  if (settings_.headlight) s << ", headlight";
  if (settings_.clip.any()) s << ", clip " << clip_text(settings_.clip);
  return s.str();
}

}  // namespace ibrac
