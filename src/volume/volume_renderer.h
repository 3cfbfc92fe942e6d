// VolumeRenderer: the ray caster of volume scenes (R_M for volumes, docs/paper-notes.md "What the
// model renderer must be").
//
// Per pixel: the view ray is clipped to the world box; samples lie at t_k = k * dt, k integer,
// measured from the camera (dt = step / |d|, so samples are a constant world distance apart),
// which makes every sample position a function of the ray alone. Each sample is a trilinear
// value; the segment between two neighbouring samples is classified with a pre-integrated
// transfer function (its color and opacity integrated over the value ramp between the two
// samples, corrected for the step length), so thin iso-bands show at any step without
// wood-grain rings. Segments are optionally shaded with Blinn-Phong on the central-difference
// gradient under a light fixed in view space (above and left of the camera), and composited
// front to back until the opacity reaches termination_opacity. The pixel's depth is the view
// depth where opacity first crosses depth_opacity, interpolated between the two samples around
// the crossing; the final color is composited over the background. Empty-space skipping jumps
// over macro cells where the transfer function is zero for every value that any segment
// ending in the cell can cover, landing on the same t-grid and re-reading the sample before the
// landing point: it skips exactly the segments that would have added nothing, so the result is
// bit for bit the same as without skipping.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "base/status.h"
#include "render/model_renderer.h"
#include "volume/segment_table.h"
#include "volume/transfer_function.h"
#include "volume/volume_io.h"
#include "volume/volume_options.h"

namespace ibrac {

// Default background of volume scenes: a dark blue-gray.
inline constexpr Rgb8 kVolumeBackground{14, 16, 22};

// The unquantized result of one ray, for tests and tools.
struct VolumeTrace {
  float r = 0, g = 0, b = 0;  // accumulated color, premultiplied by opacity, before background
  float alpha = 0;            // accumulated opacity
  float depth = kBackgroundDepth;
  int samples = 0;       // samples evaluated (skipped ones not counted)
  int cell_lookups = 0;  // macro cells looked up (empty-space skipping's work)
};

class VolumeRenderer final : public ModelRenderer {
 public:
  // Fails on settings out of range (step_voxels outside [0.01, 16], opacities outside (0, 1]).
  static StatusOr<std::shared_ptr<const VolumeRenderer>> create(
      std::shared_ptr<const VolumeData> data, TransferFunction tf, const VolumeSettings& settings,
      Rgb8 background = kVolumeBackground);

  // The same data and settings with another transfer function (the server's sessions change
  // it without reloading the data; the voxels are shared).
  StatusOr<std::shared_ptr<const VolumeRenderer>> with_transfer_function(TransferFunction tf) const;
  // Voxel counts of the data's normalized values (value_histogram()).
  std::vector<double> histogram() const { return value_histogram(data_->grid); }

  Aabb bounds() const override { return box_; }
  Rgb8 background() const override { return background_; }
  RenderSample render_pixel(const Camera& camera, int x, int y) const override;
  std::string describe() const override;
  ClipSettings clip() const override { return settings_.clip; }
  void build_lazy_state() const override {
    if (table_) table_->build_all_rows();
  }
  StatusOr<std::shared_ptr<const ModelRenderer>> with_clip(const ClipSettings& clip) const override;

  // How the march reads the volume: kScalar, the plain reads (the oracle); kLanesAvx2, the same
  // reads in SIMD lanes (volume/march_lanes.h) compiled for AVX2, for the CPUs that have it;
  // kLanes, the lanes' portable compile (SSE2 on x86-64), so that the test checks the lanes'
  // logic on any CPU, but never chosen (slower than kScalar). Every kernel gives the same bits
  // (tests compare them).
  enum class MarchKernel { kScalar, kLanes, kLanesAvx2 };
  // Whether this CPU runs `k` and this renderer's grid allows it (the lanes' offsets are 32-bit:
  // grids of fewer than 2^31 voxels).
  bool march_kernel_available(MarchKernel k) const;
  // The kernel trace() and render_pixel() use: kLanesAvx2 where available, else kScalar.
  MarchKernel march_kernel() const { return kernel_; }

  VolumeTrace trace(const Camera& camera, int x, int y) const;
  VolumeTrace trace_with(MarchKernel kernel, const Camera& camera, int x, int y) const;
  // World distance between samples along a ray.
  double step_world() const { return step_world_; }
  // World size of one voxel along the finest axis.
  double voxel_world() const { return voxel_world_; }
  // Opacity of one sample for transfer-function opacity `a` (kTfReferenceLength correction).
  double sample_alpha(double a) const;
  const TransferFunction& transfer_function() const { return tf_; }
  // The loaded data (its file values and physical geometry), and how its axes sit in the world
  // the renderer shows: the file's orientation with --up applied (the slice view's frame).
  const VolumeData& data() const { return *data_; }
  VolumeOrientation world_orientation() const {
    VolumeOrientation o;
    for (int w = 0; w < 3; ++w) {
      o.axis[w] = axis_[w];
      o.flip[w] = flip_[w];
    }
    return o;
  }
  // Fraction of macro cells that skipping jumps over (for logs and benchmarks).
  double empty_cell_fraction() const;
  // For tests, the march's fast path against its plain twin: whether the trilinear sample and
  // the gradient at (ux, uy, uz), in voxel index units, are bit for bit the same read the
  // shared way (AxisRead) as read by sample() and gradient().
  bool shared_reads_agree(double ux, double uy, double uz) const;
  // For tests, the lanes march's batch and cell walk (march_lanes.h) against their plain twins,
  // on the ray ou + t * du in voxel index units: whether samples k0 .. k0 + 3 (t = k * dt) read
  // in one SampleBatch give sample()'s values and bins and lane_sample()'s reads bit for bit, and
  // whether the walk's t_exit and cell end for macro cell (cx, cy, cz) are the scalar walk's.
  bool batch_reads_agree(const double (&ou)[3], const double (&du)[3], int64_t k0, double dt) const;
  bool cell_walk_agrees(const double (&ou)[3], const double (&du)[3], int cx, int cy, int cz) const;
  // For tests: whether the cells' value bins taken one axis at a time are those of the plain
  // scan, cell by cell.
  bool cell_scan_agrees() const;
  // Macro cells per axis (for those tests).
  int macro_cells(int axis) const { return cells_[axis]; }

 private:
  // The lowest and highest value bin that a segment ending in a macro cell can meet.
  struct CellBins {
    uint8_t lo = 0, hi = 0;
  };
  VolumeRenderer() = default;
  // create(), reusing `cell_bins` when given (computed by a renderer of the same data and
  // step_voxels).
  static StatusOr<std::shared_ptr<const VolumeRenderer>> create_sharing(
      std::shared_ptr<const VolumeData> data, TransferFunction tf, const VolumeSettings& settings,
      Rgb8 background, std::shared_ptr<const std::vector<CellBins>> cell_bins);

  // Inlined into trace() and gradient(): a call per sample was a third of a ray's time (perf on
  // `ibrac encode`, builtin:volume); the same operations in the same order.
  [[gnu::always_inline]] inline float sample(double ux, double uy, double uz) const;
  // Gradient in world units (value per world unit), by central differences one voxel apart.
  [[gnu::always_inline]] inline Vec3 gradient(double ux, double uy, double uz) const;
  // The march's fast path, the same values as sample() and gradient() (tests compare them):
  // one axis of a trilinear read (the lower corner's offset into voxels_, the fraction), so
  // that a sample's reads on each axis are made once and the gradient's six neighbours share
  // the other two axes' reads with the sample at their center.
  struct AxisRead {
    int64_t offset;
    float f;
  };
  [[gnu::always_inline]] inline AxisRead axis_read(double u, int a) const;
  // A trilinear read's four lerps along x (rows y0/y1, z0/z1), then its lerps along y and z.
  struct RowLerps {
    float c00, c10, c01, c11;
  };
  [[gnu::always_inline]] inline RowLerps row_lerps(const AxisRead& x, const AxisRead& y,
                                                   const AxisRead& z) const;
  [[gnu::always_inline]] static inline float yz_lerps(const RowLerps& r, float fy, float fz);
  // One lerp along x of the row at `v`: v[0] to v[dx] by f.
  [[gnu::always_inline]] static inline float lerp_row(const float* v, int64_t dx, float f) {
    return v[0] + (v[dx] - v[0]) * f;
  }
  [[gnu::always_inline]] inline float trilinear(const AxisRead& x, const AxisRead& y,
                                                const AxisRead& z) const;
  // `center`: row_lerps(x, y, z), which the y and z neighbours share where no axis is clamped.
  [[gnu::always_inline]] inline Vec3 gradient_shared(double ux, double uy, double uz,
                                                     const AxisRead& x, const AxisRead& y,
                                                     const AxisRead& z,
                                                     const RowLerps& center) const;
  // trace() with the scalar reads or those in lanes (always inlined into its callers); kUnitX:
  // the lanes load a row's two voxels at once (the x axis has more than one voxel).
  template <bool kLanes, bool kUnitX>
  VolumeTrace march(const Camera& camera, int x, int y) const;
  VolumeTrace march_lanes_avx2(const Camera& camera, int x, int y) const;
  // The gradient in world units from the one in voxel units (gu[a]: axis a of the volume).
  [[gnu::always_inline]] inline Vec3 world_gradient(const double (&gu)[3]) const;
  // The ray parameter t before which the ray ou + t * du (voxel index units) stays in macro
  // cell (cx, cy, cz), with a margin against rounding.
  double cell_end(int cx, int cy, int cz, const double (&ou)[3], const double (&du)[3]) const;
  // The cells' value bins: one axis at a time, and its plain twin, each cell's box voxel by voxel.
  std::shared_ptr<const std::vector<CellBins>> scan_cell_bins() const;
  std::shared_ptr<const std::vector<CellBins>> scan_cell_bins_plain() const;
  void build_macro_cells();

  std::shared_ptr<const VolumeData> data_;
  const float* voxels_ = nullptr;
  TransferFunction tf_;
  VolumeSettings settings_;
  Rgb8 background_;
  Aabb box_;
  ClipRegion clip_;  // settings_.clip in the world box
  int n_[3] = {0, 0, 0};
  int64_t stride_[3] = {0, 0, 0};       // index step per axis
  int64_t next_[3] = {0, 0, 0};         // stride, or 0 on a one-voxel axis
  int last_cell_index_[3] = {0, 0, 0};  // largest lower corner of a trilinear cell
  double index_hi_[3] = {0, 0, 0};      // n_ - 1, the largest index a read is clamped to
  MarchKernel kernel_ = MarchKernel::kScalar;
  // World axis w shows volume axis axis_[w], mirrored when flip_[w]; scale_[w] voxels per unit.
  int axis_[3] = {0, 1, 2};
  bool flip_[3] = {false, false, false};
  double scale_[3] = {1, 1, 1};
  double voxel_world_ = 1;
  double step_world_ = 1;
  // Pre-integrated segments (segment_table.h), shared by the renderers with the same transfer
  // function and step, rows built as rays need them.
  std::shared_ptr<const SegmentTable> table_;
  // Macro cells of kCell^3 voxels; empty_[c] != 0 when the pre-integrated table is zero for
  // every segment whose end sample lies in the cell (its start lies within one step of it).
  // The cells' value ranges are the transfer function's business only through empty_, so they
  // are shared with the renderers made by with_transfer_function and with_clip. 8^3 voxels: 4^3
  // took 2.3% fewer instructions for serve's builtin:volume P-frames but more time in alternated
  // runs (docs/results.md, session 13; probably its look-ups, each with a division the march
  // waits for, and their branches).
  static constexpr int kCellShift = 3;
  static constexpr int kCell = 1 << kCellShift;
  int cells_[3] = {0, 0, 0};
  std::shared_ptr<const std::vector<CellBins>> cell_bins_;
  std::vector<uint8_t> empty_;
};

}  // namespace ibrac
