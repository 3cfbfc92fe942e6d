#include "volume/segment_table.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace ibrac {

namespace {

constexpr int kFine = SegmentTable::kFine;
constexpr int kBins = SegmentTable::kBins;
// Opacities are capped just below 1 so that extinction stays finite.
constexpr double kMaxOpacity = 1.0 - 1e-6;

// The fine index of a bin's value: bins [b0, b1] integrate fine entries [fine_of(b0), fine_of(b1)].
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// The live tables, for shared(): expired ones are dropped at each look-up.
struct TableCache {
  std::mutex lock;
  std::vector<std::weak_ptr<const SegmentTable>> tables;
};

TableCache& table_cache() {
  static TableCache* cache = new TableCache();  // never destroyed: renderers may outlive main
  return *cache;
}

}  // namespace

void SegmentTable::init(const TransferFunction& tf, double step_world) {
  step_world_ = step_world;
  extinction_.resize(kFine);
  for (auto& c : color_) c.resize(kFine);
  for (int i = 0; i < kFine; ++i) {
    const TfPoint p = tf.evaluate(static_cast<double>(i) / (kFine - 1));
    const double a = std::min(p.a, kMaxOpacity);
    extinction_[i] = a > 0 ? -std::log1p(-a) / kTfReferenceLength : 0.0;
    color_[0][i] = p.r;
    color_[1][i] = p.g;
    color_[2][i] = p.b;
  }
  // Prefix sums of extinction and extinction-weighted color over the fine entries.
  sum_e_.assign(kFine + 1, 0.0);
  for (auto& c : sum_c_) c.assign(kFine + 1, 0.0);
  for (int i = 0; i < kFine; ++i) {
    sum_e_[i + 1] = sum_e_[i] + extinction_[i];
    for (int c = 0; c < 3; ++c) sum_c_[c][i + 1] = sum_c_[c][i] + extinction_[i] * color_[c][i];
  }
}

void SegmentTable::allocate_rows() {
  rows_.reset(new std::atomic<Entry*>[kBins]);
  for (int i = 0; i < kBins; ++i) rows_[i].store(nullptr, std::memory_order_relaxed);
  row_lock_.reset(new std::mutex[kBins]);
}

SegmentTable::~SegmentTable() {
  if (!rows_) return;
  for (int i = 0; i < kBins; ++i) delete[] rows_[i].load(std::memory_order_acquire);
}

bool SegmentTable::same_inputs(const SegmentTable& other) const {
  if (std::memcmp(&step_world_, &other.step_world_, sizeof step_world_) != 0) return false;
  if (!same_bits(extinction_, other.extinction_)) return false;
  for (int c = 0; c < 3; ++c) {
    if (!same_bits(color_[c], other.color_[c])) return false;
  }
  return true;
}

std::shared_ptr<const SegmentTable> SegmentTable::create(const TransferFunction& tf,
                                                         double step_world) {
  std::shared_ptr<SegmentTable> t(new SegmentTable());
  t->init(tf, step_world);
  t->allocate_rows();
  return t;
}

std::shared_ptr<const SegmentTable> SegmentTable::shared(const TransferFunction& tf,
                                                         double step_world) {
  std::shared_ptr<SegmentTable> fresh(new SegmentTable());
  fresh->init(tf, step_world);
  TableCache& cache = table_cache();
  std::lock_guard<std::mutex> hold(cache.lock);
  std::erase_if(cache.tables, [](const auto& w) { return w.expired(); });
  for (const auto& w : cache.tables) {
    std::shared_ptr<const SegmentTable> live = w.lock();
    if (live && live->same_inputs(*fresh)) return live;
  }
  fresh->allocate_rows();
  cache.tables.push_back(fresh);
  return fresh;
}

// A segment whose value runs from bin i to bin j sees the mean extinction of the values in
// between over one step: opacity 1 - exp(-mean * step), the Beer-Lambert law. Its color is
// the extinction-weighted mean color (self-attenuation inside one step is neglected, the
// usual pre-integration approximation). For i == j this is the plain opacity correction
// 1 - (1 - a)^(step / reference).
std::vector<SegmentTable::Entry> SegmentTable::build_plain() const {
  std::vector<Entry> segment(static_cast<size_t>(kBins) * kBins);
  for (int i = 0; i < kBins; ++i) {
    for (int j = 0; j < kBins; ++j) {
      const int lo = fine_of(std::min(i, j)), hi = fine_of(std::max(i, j));
      const double count = hi - lo + 1;
      const double e = sum_e_[hi + 1] - sum_e_[lo];  // exactly 0 when every entry is 0
      Entry& out = segment[static_cast<size_t>(i) * kBins + j];
      if (!(e > 0)) {
        out = {0, 0, 0, 0};
        continue;
      }
      const double alpha = -std::expm1(-e / count * step_world_);
      out.a = static_cast<float>(alpha);
      out.r = static_cast<float>(alpha * (sum_c_[0][hi + 1] - sum_c_[0][lo]) / e);
      out.g = static_cast<float>(alpha * (sum_c_[1][hi + 1] - sum_c_[1][lo]) / e);
      out.b = static_cast<float>(alpha * (sum_c_[2][hi + 1] - sum_c_[2][lo]) / e);
    }
  }
  return segment;
}

// Row `front` by build_plain's expressions: back bins below the front bin integrate
// [fine_of(back), fine_of(front)], the others [fine_of(front), fine_of(back)].
const SegmentTable::Entry* SegmentTable::build_row(int front) const {
  std::lock_guard<std::mutex> hold(row_lock_[front]);
  if (const Entry* built = rows_[front].load(std::memory_order_acquire)) return built;  // meanwhile
  std::unique_ptr<Entry[]> row(new Entry[kBins]);
  Entry* out = row.get();
  const int f = fine_of(front);
  for (int j = 0; j < kBins; ++j) {
    const int lo = j < front ? fine_of(j) : f, hi = j < front ? f : fine_of(j);
    const double count = hi - lo + 1;
    const double e = sum_e_[hi + 1] - sum_e_[lo];
    if (!(e > 0)) {
      out[j] = {0, 0, 0, 0};
      continue;
    }
    const double alpha = -std::expm1(-e / count * step_world_);
    out[j].a = static_cast<float>(alpha);
    out[j].r = static_cast<float>(alpha * (sum_c_[0][hi + 1] - sum_c_[0][lo]) / e);
    out[j].g = static_cast<float>(alpha * (sum_c_[1][hi + 1] - sum_c_[1][lo]) / e);
    out[j].b = static_cast<float>(alpha * (sum_c_[2][hi + 1] - sum_c_[2][lo]) / e);
  }
  rows_[front].store(row.release(), std::memory_order_release);
  return out;
}

void SegmentTable::build_all_rows() const {
  for (int front = 0; front < kBins; ++front)
    if (!rows_[front].load(std::memory_order_acquire)) (void)build_row(front);
}

int SegmentTable::rows_built() const {
  int n = 0;
  for (int i = 0; i < kBins; ++i) n += rows_[i].load(std::memory_order_acquire) != nullptr;
  return n;
}

}  // namespace ibrac
