// SegmentTable: the pre-integrated transfer function of the volume ray caster
// (volume_renderer.h): for every pair of quantized sample values (front bin, back bin), the
// opacity and opacity-weighted color of one step whose value runs linearly from front to back.
//
// The table is a pure function of the transfer function's values at kFine points and of the
// step length, so it is built lazily and shared:
// - a row (one front bin, every back bin) is computed the first time a ray asks for it, under
//   that row's lock, and published with release/acquire; every entry is computed by the same
//   expressions as the plain construction (build_plain, the oracle its test compares with entry
//   for entry), so which rows were built, in which order, on which thread, changes no bit;
// - shared() hands every renderer whose transfer function and step give the same kFine values
//   the same table (a process-wide cache of the live tables), so a clip change, or a second
//   session with the same transfer function, builds nothing.
// A small render (the fuzz targets' 8 x 6 frames) builds only the rows its rays meet.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "volume/transfer_function.h"

namespace ibrac {

class SegmentTable {
 public:
  // The transfer function is integrated at kFine values; segments are tabulated between kBins
  // quantized sample values (8-bit data keeps all its levels).
  static constexpr int kFine = 4096;
  static constexpr int kBins = 256;

  // The fine index of a bin's value: bins [b0, b1] integrate fine entries
  // [fine_of(b0), fine_of(b1)].
  static int fine_of(int bin) {
    return static_cast<int>(static_cast<int64_t>(bin) * (kFine - 1) / (kBins - 1));
  }

  struct Entry {
    float r, g, b, a;
  };

  // The table of `tf` for samples `step_world` apart: a live table with the same kFine values
  // and step if there is one, else a new one (no row built yet).
  static std::shared_ptr<const SegmentTable> shared(const TransferFunction& tf, double step_world);
  // A new table, never shared (for tests and benchmarks).
  static std::shared_ptr<const SegmentTable> create(const TransferFunction& tf, double step_world);

  // Entries [front][0 .. kBins), built on first use; thread-safe.
  const Entry* row(int front) const {
    if (const Entry* built = rows_[front].load(std::memory_order_acquire)) return built;
    return build_row(front);
  }

  // row() for a caller that looks rows up in a loop: the slots' address read once (an acquire
  // load makes the compiler read rows_ again after every look-up otherwise).
  using RowSlots = const std::atomic<Entry*>*;
  RowSlots row_slots() const { return rows_.get(); }
  const Entry* row(RowSlots slots, int front) const {
    if (const Entry* built = slots[front].load(std::memory_order_acquire)) return built;
    return build_row(front);
  }

  // The whole table the plain way, [front * kBins + back], every entry in one loop: the
  // construction the renderer used before the table was lazy, kept as the oracle.
  std::vector<Entry> build_plain() const;
  // Rows built so far (for tests and benchmarks).
  int rows_built() const;
  // Builds every row not built yet (1 MiB in all): what ModelRenderer::build_lazy_state asks.
  void build_all_rows() const;

  // Extinction per world unit at the kFine values (zero where the transfer function is
  // transparent: empty-space skipping asks which values can add anything).
  const std::vector<double>& extinction() const { return extinction_; }
  double step_world() const { return step_world_; }

  SegmentTable(const SegmentTable&) = delete;
  SegmentTable& operator=(const SegmentTable&) = delete;
  ~SegmentTable();

 private:
  SegmentTable() = default;
  // The kFine values of `tf` and their prefix sums.
  void init(const TransferFunction& tf, double step_world);
  // Room for the rows, none built.
  void allocate_rows();
  bool same_inputs(const SegmentTable& other) const;
  const Entry* build_row(int front) const;

  double step_world_ = 0;
  // The inputs: extinction and color at the kFine values.
  std::vector<double> extinction_, color_[3];
  // Prefix sums of extinction and extinction-weighted color, kFine + 1 entries.
  std::vector<double> sum_e_, sum_c_[3];
  // kBins rows of kBins entries, each allocated and written once, under its lock, then
  // published; null until then. A row apiece (4 KiB) keeps a small render from touching, or
  // zeroing, the whole 1 MiB.
  mutable std::unique_ptr<std::atomic<Entry*>[]> rows_;
  mutable std::unique_ptr<std::mutex[]> row_lock_;
};

}  // namespace ibrac
