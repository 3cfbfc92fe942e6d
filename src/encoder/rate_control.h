// Rate control for the .ibrac stream (`ibrac encode --target-psnr DB`, `--max-bitrate BITS`;
// issue 9). Bitstream version 2 carries the tolerance and `near` once, in the sequence header
// (docs/bitstream.md 2), so a stream's only per-frame freedom is where its references lie: the
// controller chooses `near` once, from the target and the first reference, and then places each
// reference where the frames it serves stop meeting the target (or where the bit budget can pay
// for one). It never renders a whole frame to judge one: R_M renders a stratified sample of
// pixels, one in every kSampleBlock x kSampleBlock block, and the derived frame's error there
// estimates its MSE (docs/results.md, "Rate control").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "encoder/encoder.h"
#include "render/model_renderer.h"

namespace ibrac {

// One sample pixel per 5 x 5 block, 4% of the pixels (10,609 on 512x512), but at least
// kMinSamples: smaller frames get smaller blocks (128x128: 2 x 2, 64x64: every pixel), since
// R_I's error sits on few pixels and a few hundred samples miss it by 2-3 dB (docs/results.md).
inline constexpr int kSampleBlock = 5;
inline constexpr int kMinSamples = 2048;
// The block side for a frame: the largest of 1 .. kSampleBlock that leaves kMinSamples blocks.
int sample_block(int width, int height);
// Standard errors added to the sample's MSE before it is compared with the target.
inline constexpr double kEstimateMargin = 2.0;
// The largest `near` the controller picks: the range docs/results.md measured (0..4).
inline constexpr int kRateControlMaxNear = 4;

// A sample pixel and its weight: the block's pixels per unit of the probability it was drawn
// with (its squared error times this estimates the block's sum).
struct WeightedSample {
  uint32_t index = 0;  // row-major
  double pixels_per_weight = 1;
};

// The sample of a derived frame numbered `frame_number`: in each block of sample_block() a side
//  (clipped at the image's edge) one pixel, drawn by a hash of the block and the frame with
// probability proportional to 1 + the pixel's largest channel step to its right and lower
// neighbours (R_I's errors lie where the image changes), so that the sample moves from frame to
// frame and looks at outlines and texture more often. Row-major indices, increasing.
std::vector<WeightedSample> error_sample(const ColorImage& derived, uint32_t frame_number);

struct ErrorEstimate {
  double mse = 0;             // the sample's mean squared error over R, G and B
  double standard_error = 0;  // of that mean (the sample's spread / sqrt(n))
  size_t samples = 0;
  // PSNR of mse, and of mse + kEstimateMargin standard errors (what the controller compares).
  double psnr() const;
  double psnr_lower() const;
  // The standard error of psnr(), by the first-order (delta) rule: 10 / ln 10 x se / mse.
  double psnr_standard_error() const;
};

// The running mean of frames' estimated PSNR (the mean-PSNR target): frames whose estimate is
// exact (mse 0, a lossless copy) are left out, as bench/stream_summary.py leaves out the frames
// whose PSNR is infinite.
struct MeanPsnrTally {
  double sum_db = 0;
  double variance_db = 0;  // the sum of the frames' psnr_standard_error() squared
  size_t frames = 0;
  void add(const ErrorEstimate& e);
  void add(const MeanPsnrTally& t);
  // The mean less kEstimateMargin of its standard errors (frames assumed independent);
  // +infinity with no frame.
  double mean_lower() const;
};

// R_M renders `sample`'s pixels of `camera` and compares them with `derived` (the frame as the
// decoder shows it). Runs render_pixels (all cores, or the caller's TBB arena).
ErrorEstimate estimate_error(const ModelRenderer& renderer, const Camera& camera,
                             const ColorImage& derived, std::span<const WeightedSample> sample);

// The `near` for a target: the largest N <= kRateControlMaxNear whose error, spread evenly over
// +-N (N(N+1)/3 per channel) on the pixels that carry a depth code (the others are coded
// exactly, bitstream.md 5.5), stays within a quarter of the target's MSE; the other three
// quarters are left to R_I. `depth_fraction` is those pixels' share of the first reference.
int near_for_target(double target_psnr, double depth_fraction);

// The depth bits for a stream under rate control (docs/results.md, "Whole-stream bits"): the
// fewest, from kMinDepthBits up to kDefaultDepthBits, whose code step stays within
// tolerance / kDepthStepsPerTolerance of the inverse depth everywhere in the stream's bounds for
// every camera, so that quantizing depth cannot make a jump R_I's smoothness test sees. The
// step relative to the farthest point is (zmax / zmin - 1) / (2^B - 2), zmin and zmax as the
// depth mapping of bitstream.md 4.1 takes them. Measured on brainsmall.den's orbit (256x256,
// 120 frames): 8 bits, whose step is up to 1/12.8 of the default tolerance there, gave the same
// R_M pixels and PSNR (to 0.03 dB) as 12, for 27% fewer bits; so a step up to 1/12 of the
// tolerance is allowed.
inline constexpr double kDepthStepsPerTolerance = 12;
int depth_bits_for_path(const std::vector<Camera>& cameras, const Aabb& bounds, double tolerance);

struct RateControlConfig {
  double target_psnr = 0;  // each displayed frame's estimate at least this; 0: no target
  // The mean PSNR over the displayed frames that are not exact at least this (0: no such
  // target): a window (or, with one reference, a frame) is accepted while the running mean of
  // the estimates, less kEstimateMargin standard errors of that mean, stays at or above it, so
  // the stream spends its error budget on longer windows wherever R_I's frames stay good.
  // With target_psnr too, that is every frame's floor.
  double target_mean_psnr = 0;
  double bits_per_frame = 0;  // the budget's fill per frame; 0: no budget
  double bucket_bits = 0;     // the budget's capacity (it starts full)
  int references = 1;         // 1: a reference at the frame that needs it; 2: windows (6.7)
  size_t initial_window = 6;  // two references: the first window's length in frames
};

// What the controller spent to decide, for its report line.
struct RateControlCounts {
  uint64_t sample_pixels = 0;       // R_M pixels of the error samples
  uint64_t frame_pixels = 0;        // pixels of the displayed frames, for the share
  uint32_t discarded_p_frames = 0;  // trial P-frames coded and thrown away
  uint64_t discarded_residual_pixels = 0;
  uint32_t discarded_references = 0;  // trial references (full renders) thrown away
  uint32_t below_target = 0;          // frames sent with an estimate under the target
  uint32_t over_budget = 0;           // frames sent while the budget was empty
};

// A frame to write, in stream order. `display_index` is its camera's index on the path;
// `reference_copy` marks a hidden reference's own displayed frame (a P-frame from it alone).
using EmitFrame =
    std::function<Status(EncodedFrame&& frame, size_t display_index, bool reference_copy)>;

// Encodes `cameras` through `encoder` (created with max_references >= config.references),
// calling `emit` for every record in stream order. `first_reference`, if given, is frame 0's
// reference already rendered (render_reference) for the encoder's stream.
Status encode_with_rate_control(Encoder& encoder, const ModelRenderer& renderer,
                                const std::vector<Camera>& cameras, const RateControlConfig& config,
                                const EmitFrame& emit, RateControlCounts* counts,
                                std::optional<Reference> first_reference = std::nullopt);

}  // namespace ibrac
