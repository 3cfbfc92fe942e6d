#include "encoder/rate_control.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "base/hash.h"
#include "decoder/depth_mapping.h"

namespace ibrac {
namespace {

double psnr_of_mse(double mse) {
  if (!(mse > 0)) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double mse_of_psnr(double psnr) {
  return 255.0 * 255.0 / std::pow(10.0, psnr / 10.0);
}

// The sample's pixel in a block: FNV-1a (base/hash.h) of the block's and the frame's numbers.
uint32_t block_hash(uint32_t block, uint32_t frame_number) {
  const uint32_t words[2] = {block, frame_number};
  const uint64_t h = fnv1a64(reinterpret_cast<const uint8_t*>(words), sizeof words);
  return static_cast<uint32_t>(h ^ (h >> 32));
}

double frame_bits(const EncodedFrame& f) {
  return 8.0 * static_cast<double>(f.record.size());
}

// The budget: a bucket that fills by bits_per_frame before each displayed frame, up to its
// capacity, and empties by each record's bits (hidden references included).
class Budget {
 public:
  explicit Budget(const RateControlConfig& c)
      : on_(c.bits_per_frame > 0),
        fill_(c.bits_per_frame),
        capacity_(c.bucket_bits),
        level_(c.bucket_bits) {}
  bool on() const { return on_; }
  double fill() const { return fill_; }
  // The credit a frame coded next could spend (its own fill included).
  double credit() const { return std::min(capacity_, level_ + fill_); }
  double level() const { return level_; }
  void next_frame() { level_ = std::min(capacity_, level_ + fill_); }
  // Spends `bits`; false when that overdraws the bucket.
  bool spend(double bits) {
    level_ -= bits;
    return level_ >= 0 || !on_;
  }

 private:
  bool on_;
  double fill_, capacity_, level_;
};

// Windows coded after a failed one before the controller tries that length again.
constexpr size_t kRetryAfter = 8;
// Under the mean target, how far above it the running mean must stay for the next window to
// grow, dB.
constexpr double kMeanSpare = 0.25;

class Controller {
 public:
  Controller(Encoder& encoder, const ModelRenderer& renderer, const std::vector<Camera>& cameras,
             const RateControlConfig& config, const EmitFrame& emit, RateControlCounts* counts)
      : encoder_(encoder),
        renderer_(renderer),
        cameras_(cameras),
        config_(config),
        emit_(emit),
        counts_(*counts),
        budget_(config),
        center_(encoder.header().bounds.center()) {}

  Status run(std::optional<Reference> first_reference) {
    if (cameras_.empty()) return Status::Ok();
    EncodedFrame first;
    if (first_reference) {
      IBRAC_ASSIGN_OR_RETURN(first, encoder_.encode_reference(std::move(*first_reference), 0));
    } else {
      IBRAC_ASSIGN_OR_RETURN(first, encoder_.encode_placed_reference(cameras_[0], 0, 0, false));
    }
    reference_bits_ = frame_bits(first);
    if (has_mean()) tally_.add(estimate(first, 0));
    // Until a window has been coded: a P-frame a tenth of a reference, a copy its header.
    p_bits_ = 0.1 * reference_bits_;
    copy_bits_ = 8.0 * 134;
    IBRAC_RETURN_IF_ERROR(send(std::move(first), 0, false, true));
    return config_.references == 2 ? run_windows() : run_one_reference();
  }

 private:
  bool has_floor() const { return config_.target_psnr > 0; }
  bool has_mean() const { return config_.target_mean_psnr > 0; }
  bool has_target() const { return has_floor() || has_mean(); }

  ErrorEstimate estimate(const EncodedFrame& frame, size_t f) {
    const Camera& c = cameras_[f];
    const std::vector<WeightedSample> sample =
        error_sample(frame.derived, static_cast<uint32_t>(f));
    counts_.sample_pixels += sample.size();
    return estimate_error(renderer_, c, frame.derived, sample);
  }

  bool meets_floor(const ErrorEstimate& e) const {
    return !has_floor() || e.psnr_lower() >= config_.target_psnr;
  }

  // Whether the stream's running mean, with `more` frames added, still meets the mean target.
  bool mean_allows(const MeanPsnrTally& more) const {
    if (!has_mean()) return true;
    MeanPsnrTally t = tally_;
    t.add(more);
    return t.mean_lower() >= config_.target_mean_psnr;
  }
  bool mean_allows(const ErrorEstimate& e) const {
    MeanPsnrTally one;
    one.add(e);
    return mean_allows(one);
  }

  // Writes a record; `displayed` frames draw the budget's fill first. The budget is checked
  // after each frame with one reference, and at the end of each window with two (its hidden
  // reference, sent first, is paid by the fills of the frames it serves): `checked`.
  Status send(EncodedFrame&& frame, size_t f, bool copy, bool displayed, bool checked = true) {
    if (displayed) {
      budget_.next_frame();
      counts_.frame_pixels += static_cast<uint64_t>(cameras_[f].width) * cameras_[f].height;
    }
    if (!budget_.spend(frame_bits(frame)) && checked) ++counts_.over_budget;
    return emit_(std::move(frame), f, copy);
  }

  void discard(const EncodedFrame& p) {
    ++counts_.discarded_p_frames;
    counts_.discarded_residual_pixels += p.stats.residual_pixels;
  }

  // One reference: each frame a P-frame from it while the estimate meets the target, else a
  // new reference at that frame (if the budget can pay for one).
  Status run_one_reference() {
    const uint8_t slot0[1] = {0};
    for (size_t f = 1; f < cameras_.size(); ++f) {
      const uint32_t number = static_cast<uint32_t>(f);
      const bool affordable = !budget_.on() || budget_.credit() >= reference_bits_;
      if (!has_target() && affordable) {
        IBRAC_RETURN_IF_ERROR(place_reference(f));
        continue;
      }
      IBRAC_ASSIGN_OR_RETURN(EncodedFrame p,
                             encoder_.encode_predicted_from(cameras_[f], number, slot0));
      ErrorEstimate e;
      if (has_target()) e = estimate(p, f);
      const bool good = !has_target() || (meets_floor(e) && mean_allows(e));
      if (good || !affordable) {
        if (!good) ++counts_.below_target;
        if (has_mean()) tally_.add(e);
        IBRAC_RETURN_IF_ERROR(send(std::move(p), f, false, true));
        continue;
      }
      discard(p);
      IBRAC_RETURN_IF_ERROR(place_reference(f));
    }
    return Status::Ok();
  }

  Status place_reference(size_t f) {
    IBRAC_ASSIGN_OR_RETURN(EncodedFrame r, encoder_.encode_placed_reference(
                                               cameras_[f], static_cast<uint32_t>(f), 0, false));
    reference_bits_ = frame_bits(r);
    if (has_mean()) tally_.add(estimate(r, f));
    return send(std::move(r), f, false, true);
  }

  // The shortest window [a, a + L] the budget can pay for by its end, from the last window's
  // sizes: the hidden reference, L - 1 P-frames and the reference's copy against L fills.
  size_t budget_window(size_t a) const {
    const size_t longest = cameras_.size() - 1 - a;
    if (!budget_.on()) return 1;
    for (size_t len = 1; len <= longest; ++len) {
      const double spent = reference_bits_ + static_cast<double>(len - 1) * p_bits_ + copy_bits_;
      const double earned = static_cast<double>(len) * budget_.fill();
      if (budget_.level() - spent + earned >= 0) return len;
    }
    return longest;
  }

  // Two references (bitstream 6.7): windows [a, b] with a reference at each end, b coded ahead
  // as a hidden reference; a window whose frames miss the target is tried again shorter.
  Status run_windows() {
    const size_t last = cameras_.size() - 1;
    size_t a = 0, len = std::max<size_t>(1, config_.initial_window);
    // The shortest length that failed lately (0: none), and the windows coded since.
    size_t ceiling = 0, since_failure = 0;
    uint8_t slot_a = 0;
    while (a < last) {
      const size_t floor_len = budget_window(a);
      if (!has_target()) len = floor_len;
      len = std::clamp(len, floor_len, last - a);
      const size_t b = a + len;
      const uint8_t slot_b = static_cast<uint8_t>(1 - slot_a);
      IBRAC_ASSIGN_OR_RETURN(
          EncodedFrame hidden,
          encoder_.encode_placed_reference(cameras_[b], static_cast<uint32_t>(b), slot_b, true));
      // The frames between, the middle first: the farthest from both references fails first.
      std::vector<size_t> order;
      for (size_t f = a + 1; f < b; ++f) order.push_back(f);
      std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) {
        const auto off = [&](size_t f) { return std::abs(2.0 * f - double(a) - double(b)); };
        return off(x) < off(y);
      });
      std::vector<std::optional<EncodedFrame>> frames(len);
      double lowest = std::numeric_limits<double>::infinity();
      MeanPsnrTally window;  // the window's displayed frames, its reference's copy included
      bool failed = false;
      for (size_t f : order) {
        const bool b_first = view_change_degrees(cameras_[b], cameras_[f], center_) <
                             view_change_degrees(cameras_[a], cameras_[f], center_);
        const uint8_t slots[2] = {b_first ? slot_b : slot_a, b_first ? slot_a : slot_b};
        IBRAC_ASSIGN_OR_RETURN(EncodedFrame p, encoder_.encode_predicted_from(
                                                   cameras_[f], static_cast<uint32_t>(f), slots));
        if (has_target()) {
          const ErrorEstimate e = estimate(p, f);
          lowest = std::min(lowest, e.psnr_lower());
          window.add(e);
          if (!meets_floor(e)) {
            if (len > floor_len) {
              discard(p);
              failed = true;
              break;
            }
            ++counts_.below_target;
          }
        }
        frames[f - a] = std::move(p);
      }
      // The mean target: the window's frames and its copy of b (which shows the hidden
      // reference's colors exactly: `hidden.derived`) must leave the running mean above it.
      if (!failed && has_mean()) {
        window.add(estimate(hidden, b));
        if (!mean_allows(window)) {
          if (len > floor_len) {
            failed = true;
          } else {
            ++counts_.below_target;
          }
        }
      }
      if (failed) {
        for (const auto& p : frames)
          if (p) discard(*p);
        ++counts_.discarded_references;
        // Not this long again for kRetryAfter windows: each try costs a full render.
        ceiling = len;
        since_failure = 0;
        len = std::max(floor_len, len - std::max<size_t>(1, len / 4));
        continue;
      }
      reference_bits_ = frame_bits(hidden);
      const bool mean_spare = has_mean() && [&] {
        MeanPsnrTally t = tally_;
        t.add(window);
        return t.mean_lower() >= config_.target_mean_psnr + kMeanSpare;
      }();
      if (has_mean()) tally_.add(window);
      IBRAC_RETURN_IF_ERROR(send(std::move(hidden), b, false, false, false));
      double p_sum = 0;
      for (size_t f = a + 1; f < b; ++f) {
        p_sum += frame_bits(*frames[f - a]);
        IBRAC_RETURN_IF_ERROR(send(std::move(*frames[f - a]), f, false, true, false));
      }
      if (b > a + 1) p_bits_ = p_sum / static_cast<double>(b - a - 1);
      const uint8_t own[1] = {slot_b};
      IBRAC_ASSIGN_OR_RETURN(EncodedFrame copy, encoder_.encode_predicted_from(
                                                    cameras_[b], static_cast<uint32_t>(b), own));
      copy_bits_ = frame_bits(copy);
      IBRAC_RETURN_IF_ERROR(send(std::move(copy), b, true, true));
      // A window whose worst frame had half a decibel to spare may grow by a frame; under the
      // mean target, one that left the mean kMeanSpare above it (and its worst frame half a
      // decibel above the floor, if any) by half, since its windows may grow far.
      if (++since_failure >= kRetryAfter) ceiling = 0;
      const bool floor_spare = !has_floor() || lowest >= config_.target_psnr + 0.5;
      size_t grown = len;
      if (has_mean()) {
        if (mean_spare && floor_spare) grown = len + std::max<size_t>(1, len / 2);
      } else if (has_floor() && floor_spare) {
        grown = len + 1;
      }
      if (ceiling != 0) grown = std::min(grown, std::max(len, ceiling - 1));
      len = grown;
      a = b;
      slot_a = slot_b;
    }
    return Status::Ok();
  }

  Encoder& encoder_;
  const ModelRenderer& renderer_;
  const std::vector<Camera>& cameras_;
  const RateControlConfig& config_;
  const EmitFrame& emit_;
  RateControlCounts& counts_;
  Budget budget_;
  Vec3 center_;
  double reference_bits_ = 0, p_bits_ = 0, copy_bits_ = 0;
  MeanPsnrTally tally_;  // the displayed frames so far, under the mean target
};

}  // namespace

double ErrorEstimate::psnr() const {
  return psnr_of_mse(mse);
}
double ErrorEstimate::psnr_lower() const {
  return psnr_of_mse(mse + kEstimateMargin * standard_error);
}
double ErrorEstimate::psnr_standard_error() const {
  if (!(mse > 0)) return 0;
  return 10.0 / std::log(10.0) * standard_error / mse;
}

void MeanPsnrTally::add(const ErrorEstimate& e) {
  if (!(e.mse > 0)) return;  // exact: no PSNR to average
  sum_db += e.psnr();
  const double se = e.psnr_standard_error();
  variance_db += se * se;
  ++frames;
}
void MeanPsnrTally::add(const MeanPsnrTally& t) {
  sum_db += t.sum_db;
  variance_db += t.variance_db;
  frames += t.frames;
}
double MeanPsnrTally::mean_lower() const {
  if (frames == 0) return std::numeric_limits<double>::infinity();
  const double n = static_cast<double>(frames);
  return (sum_db - kEstimateMargin * std::sqrt(variance_db)) / n;
}

namespace {

// The weight of a pixel of the derived frame: 1 plus its largest channel step to the right and
// down neighbours. R_I's errors lie where the image changes (resampled texture, outlines), so
// the sample looks there more often; the estimate divides by the weight, so it stays unbiased.
double contrast_weight(const ColorImage& img, int x, int y) {
  const Rgb8 p = img.pixels[static_cast<size_t>(y) * img.width + x];
  int step = 0;
  const auto take = [&](const Rgb8 q) {
    step = std::max({step, std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b)});
  };
  if (x + 1 < img.width) take(img.pixels[static_cast<size_t>(y) * img.width + x + 1]);
  if (y + 1 < img.height) take(img.pixels[static_cast<size_t>(y + 1) * img.width + x]);
  return 1.0 + step;
}

}  // namespace

int sample_block(int width, int height) {
  for (int side = kSampleBlock; side > 1; --side)
    if (static_cast<int64_t>((width + side - 1) / side) * ((height + side - 1) / side) >=
        kMinSamples)
      return side;
  return 1;
}

std::vector<WeightedSample> error_sample(const ColorImage& derived, uint32_t frame_number) {
  const int width = derived.width, height = derived.height;
  const int block = sample_block(width, height);
  std::vector<WeightedSample> out;
  const int bw = (width + block - 1) / block;
  const int bh = (height + block - 1) / block;
  out.reserve(static_cast<size_t>(bw) * bh);
  std::vector<double> weights;
  for (int by = 0; by < bh; ++by) {
    const int y0 = by * block, rows = std::min(block, height - y0);
    const size_t band = out.size();
    for (int bx = 0; bx < bw; ++bx) {
      const int x0 = bx * block, cols = std::min(block, width - x0);
      weights.clear();
      double total = 0;
      for (int y = y0; y < y0 + rows; ++y)
        for (int x = x0; x < x0 + cols; ++x) {
          weights.push_back(contrast_weight(derived, x, y));
          total += weights.back();
        }
      // A uniform number in [0, 1) from the block's hash picks the pixel, with probability
      // weight / total.
      const uint32_t h = block_hash(static_cast<uint32_t>(by * bw + bx), frame_number);
      const double u = static_cast<double>(h) / 4294967296.0 * total;
      size_t cell = 0;
      for (double acc = weights[0]; acc <= u && cell + 1 < weights.size(); acc += weights[++cell]) {
      }
      const int x = x0 + static_cast<int>(cell) % cols, y = y0 + static_cast<int>(cell) / cols;
      // The block's pixels per unit of probability: a pixel's squared error times this is an
      // unbiased estimate of the block's sum.
      out.push_back({static_cast<uint32_t>(y * width + x), total / weights[cell]});
    }
    // A band of blocks spans several rows: sort so that the indices increase.
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(band), out.end(),
              [](const WeightedSample& a, const WeightedSample& b) { return a.index < b.index; });
  }
  return out;
}

ErrorEstimate estimate_error(const ModelRenderer& renderer, const Camera& camera,
                             const ColorImage& derived, std::span<const WeightedSample> sample) {
  ErrorEstimate e;
  e.samples = sample.size();
  if (sample.empty()) return e;
  std::vector<uint32_t> indices;
  indices.reserve(sample.size());
  for (const WeightedSample& s : sample) indices.push_back(s.index);
  std::vector<RenderSample> truth(sample.size());
  render_pixels(renderer, camera, indices, truth);
  // Each block's estimated sum of squared errors; the frame's MSE is their total over the
  // pixels, its standard error from their spread (blocks of nearly equal size).
  double sum = 0, sum_sq = 0;
  for (size_t i = 0; i < sample.size(); ++i) {
    const Rgb8 a = derived.pixels[sample[i].index], t = truth[i].color;
    const double dr = double(a.r) - t.r, dg = double(a.g) - t.g, db = double(a.b) - t.b;
    const double block_sum = (dr * dr + dg * dg + db * db) / 3.0 * sample[i].pixels_per_weight;
    sum += block_sum;
    sum_sq += block_sum * block_sum;
  }
  const double n = static_cast<double>(sample.size());
  const double pixels = static_cast<double>(derived.width) * derived.height;
  e.mse = sum / pixels;
  const double variance = n > 1 ? std::max(0.0, (sum_sq - sum * sum / n) / (n - 1)) : 0.0;
  // n blocks, each of about pixels / n: the mean's variance scaled to the frame.
  e.standard_error = std::sqrt(variance / n) * n / pixels;
  return e;
}

int depth_bits_for_path(const std::vector<Camera>& cameras, const Aabb& bounds, double tolerance) {
  double worst_ratio = 1;  // the largest zmax / zmin over the path
  for (const Camera& c : cameras) {
    const DepthMapping m = depth_mapping_for(c, bounds, kMinDepthBits);
    worst_ratio = std::max(worst_ratio, m.inv_near / m.inv_far);
  }
  const double allowed = tolerance / kDepthStepsPerTolerance;
  for (int bits = kMinDepthBits; bits < kDefaultDepthBits; ++bits)
    if ((worst_ratio - 1) / (std::ldexp(1.0, bits) - 2) <= allowed) return bits;
  return kDefaultDepthBits;
}

int near_for_target(double target_psnr, double depth_fraction) {
  const double allowed = 0.25 * mse_of_psnr(target_psnr);
  const double share = std::clamp(depth_fraction, 0.0, 1.0);
  int near = 0;
  for (int n = 1; n <= kRateControlMaxNear; ++n)
    if (share * n * (n + 1) / 3.0 <= allowed) near = n;
  return near;
}

Status encode_with_rate_control(Encoder& encoder, const ModelRenderer& renderer,
                                const std::vector<Camera>& cameras, const RateControlConfig& config,
                                const EmitFrame& emit, RateControlCounts* counts,
                                std::optional<Reference> first_reference) {
  if (config.references != 1 && config.references != 2)
    return invalid_argument("rate control places 1 or 2 references per P-frame");
  if (config.references > encoder.header().max_references)
    return invalid_argument("the stream has fewer reference slots than the rate control needs");
  Controller controller(encoder, renderer, cameras, config, emit, counts);
  return controller.run(std::move(first_reference));
}

}  // namespace ibrac
