// Rate control (rate_control.h): the error sample and its estimate, the choice of `near`, and
// the controller on a small real scene: a target it can meet is met (against R_M's full render),
// a lower target costs fewer bits, a budget is kept, and the stream decodes to the encoder's
// frames bit for bit.
#include "encoder/rate_control.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "base/hash.h"
#include "decoder/decoder.h"
#include "encoder/codec_test_util.h"
#include "imageio/psnr.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

constexpr int kW = 128, kH = 96;

std::vector<Camera> orbit(const ModelRenderer& r, int frames, double step, int w = kW, int h = kH) {
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = step;
  return *make_camera_path(spec, r.bounds(), w, h);
}

ColorImage full_render(const ModelRenderer& r, const Camera& c) {
  ColorImage img;
  render_frame(r, c, &img, nullptr);
  return img;
}

TEST(RateControl, SampleCoversEveryBlockOnceAndMovesWithTheFrame) {
  ColorImage img(kW, kH);
  for (int i = 0; i < kW * kH; ++i) img.pixels[i] = {uint8_t(i * 7), uint8_t(i), uint8_t(i / 3)};
  const int block = sample_block(kW, kH);
  EXPECT_EQ(block, 2);  // 64 x 48 = 3072 blocks >= kMinSamples; 3 x 3 would leave 1376
  EXPECT_EQ(sample_block(512, 512), kSampleBlock);
  EXPECT_EQ(sample_block(64, 64), 1);
  const std::vector<WeightedSample> a = error_sample(img, 3), b = error_sample(img, 4);
  ASSERT_EQ(a.size(), size_t(kW / block) * (kH / block));
  std::set<int> blocks;
  for (size_t i = 0; i < a.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(a[i - 1].index, a[i].index);
    }
    const int x = int(a[i].index) % kW, y = int(a[i].index) / kW;
    blocks.insert((y / block) * (kW / block) + x / block);
    EXPECT_GE(a[i].pixels_per_weight, 1.0);  // a block of 4 pixels, weights >= 1
  }
  EXPECT_EQ(blocks.size(), a.size());
  size_t moved = 0;
  for (size_t i = 0; i < a.size(); ++i) moved += a[i].index != b[i].index;
  EXPECT_GT(moved, a.size() / 2);
  const std::vector<WeightedSample> again = error_sample(img, 3);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].index, again[i].index);
}

TEST(RateControl, EstimateIsExactWhenEveryPixelIsSampledAndCloseOtherwise) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto small = orbit(*renderer, 2, 4.0, 64, 64);
  // A frame off by a known amount: the reference frame shown for the next camera.
  const ColorImage wrong = full_render(*renderer, small[0]);
  const ColorImage truth = full_render(*renderer, small[1]);
  const ErrorEstimate exact =
      estimate_error(*renderer, small[1], wrong, error_sample(wrong, 1));  // 64x64: every pixel
  EXPECT_EQ(exact.samples, 64u * 64u);
  EXPECT_NEAR(exact.mse, mse_rgb(wrong, truth), 1e-9 * mse_rgb(wrong, truth));
  EXPECT_EQ(estimate_error(*renderer, small[1], truth, error_sample(truth, 1)).mse, 0.0);

  const auto cams = orbit(*renderer, 2, 4.0);
  const ColorImage w2 = full_render(*renderer, cams[0]), t2 = full_render(*renderer, cams[1]);
  const ErrorEstimate e = estimate_error(*renderer, cams[1], w2, error_sample(w2, 1));
  EXPECT_EQ(e.samples, 3072u);  // a quarter of the pixels
  EXPECT_NEAR(e.psnr(), psnr_rgb(w2, t2), 1.0);
  EXPECT_LT(e.psnr_lower(), e.psnr());
}

TEST(RateControl, MeanTallyLeavesOutExactFramesAndSubtractsItsMargin) {
  MeanPsnrTally t;
  EXPECT_EQ(t.mean_lower(), INFINITY);
  ErrorEstimate exact;  // mse 0: a lossless copy
  t.add(exact);
  EXPECT_EQ(t.frames, 0u);
  ErrorEstimate a, b;
  a.mse = 255.0 * 255.0 / 1e3;  // 30 dB
  b.mse = 255.0 * 255.0 / 1e4;  // 40 dB
  t.add(a);
  t.add(b);
  EXPECT_EQ(t.frames, 2u);
  EXPECT_NEAR(t.mean_lower(), 35.0, 1e-9);  // no spread: the plain mean
  // A standard error of a tenth of the MSE is 0.434 dB; two frames' mean has sqrt(2) x that / 2.
  a.standard_error = 0.1 * a.mse;
  b.standard_error = 0.1 * b.mse;
  EXPECT_NEAR(a.psnr_standard_error(), 10.0 / std::log(10.0) * 0.1, 1e-12);
  MeanPsnrTally u;
  u.add(a);
  MeanPsnrTally v;
  v.add(b);
  u.add(v);
  EXPECT_NEAR(u.mean_lower(),
              35.0 - kEstimateMargin * std::sqrt(2.0) * a.psnr_standard_error() / 2.0, 1e-9);
}

TEST(RateControl, DepthBitsGrowAsTheCameraComesCloser) {
  // A unit cube seen from along z: zmin = d - 1, zmax = d + 1, so the step relative to the
  // farthest point is (zmax / zmin - 1) / (2^B - 2) = 2 / (d - 1) / (2^B - 2).
  const Aabb cube{{-1, -1, -1}, {1, 1, 1}};
  const auto at = [](double d) {
    return std::vector<Camera>{look_at({0, 0, d}, {0, 0, 0}, {0, 1, 0}, 100, 64, 64)};
  };
  const double allowed = kDefaultTolerance / kDepthStepsPerTolerance;
  // Far: 8 bits suffice. 2 / (d - 1) / 254 <= allowed for d >= 1 + 2 / (254 allowed).
  EXPECT_EQ(depth_bits_for_path(at(1 + 2.0 / (254 * allowed) + 0.01), cube, kDefaultTolerance), 8);
  EXPECT_EQ(depth_bits_for_path(at(1 + 2.0 / (254 * allowed) - 0.01), cube, kDefaultTolerance), 9);
  // A looser tolerance allows coarser codes.
  EXPECT_EQ(depth_bits_for_path(at(2.5), cube, 0.5), 8);
  // Near the box, and inside it, never more than the default.
  EXPECT_EQ(depth_bits_for_path(at(1.05), cube, kDefaultTolerance), kDefaultDepthBits);
  EXPECT_EQ(depth_bits_for_path(at(0.5), cube, kDefaultTolerance), kDefaultDepthBits);
  // The path's worst camera decides.
  std::vector<Camera> path = at(20);
  EXPECT_EQ(depth_bits_for_path(path, cube, kDefaultTolerance), 8);
  path.push_back(at(1.5)[0]);
  EXPECT_GT(depth_bits_for_path(path, cube, kDefaultTolerance), 8);
}

TEST(RateControl, NearFromTheTarget) {
  // A quarter of 39.4 dB's MSE (7.47) is 1.87: N(N+1)/3 <= 1.87 on every pixel gives N = 1.
  EXPECT_EQ(near_for_target(39.4, 1.0), 1);
  EXPECT_EQ(near_for_target(39.4, 0.12), 4);  // brainsmall's share of pixels with depth
  EXPECT_EQ(near_for_target(39.4, 0.0), kRateControlMaxNear);
  EXPECT_EQ(near_for_target(60.0, 1.0), 0);
  EXPECT_EQ(near_for_target(30.0, 1.0), 4);
}

struct Encoded {
  std::vector<uint8_t> file;
  std::vector<EncodedFrame> shown;  // displayed frames, in display order
  std::vector<size_t> display_index;
  size_t references = 0;
  RateControlCounts counts;
};

Encoded encode(const std::shared_ptr<const ModelRenderer>& renderer,
               const std::vector<Camera>& cams, const RateControlConfig& rc, int near = 0) {
  EncoderConfig cfg;
  cfg.max_references = rc.references;
  cfg.near = near;
  auto enc = std::move(Encoder::create(renderer, kW, kH, cfg).value());
  Encoded out;
  out.file = enc->sequence_header();
  const EmitFrame emit = [&](EncodedFrame&& f, size_t index, bool) {
    out.file.insert(out.file.end(), f.record.begin(), f.record.end());
    if (f.stats.type == FrameType::kIntra) ++out.references;
    if (!f.stats.hidden) {
      out.display_index.push_back(index);
      out.shown.push_back(std::move(f));
    }
    return Status::Ok();
  };
  const Status st = encode_with_rate_control(*enc, *renderer, cams, rc, emit, &out.counts);
  EXPECT_TRUE(st.ok()) << st.message();
  return out;
}

// Decodes `e.file` and checks every displayed frame against the encoder's, by pixels and hash.
void expect_decodes_bit_exact(const Encoded& e) {
  Decoder dec;
  const std::span<const uint8_t> file(e.file);
  ASSERT_TRUE(dec.set_sequence_header(file.first(80)).ok());
  size_t offset = 80, shown = 0;
  while (offset < file.size()) {
    const uint32_t n = uint32_t(file[offset]) | uint32_t(file[offset + 1]) << 8 |
                       uint32_t(file[offset + 2]) << 16 | uint32_t(file[offset + 3]) << 24;
    DecodedFrame f;
    const Status st = dec.decode_frame(file.subspan(offset, n + 4), offset, &f);
    ASSERT_TRUE(st.ok()) << st.message();
    offset += n + 4;
    if (f.hidden) continue;
    ASSERT_LT(shown, e.shown.size());
    EXPECT_EQ(f.frame_number, e.display_index[shown]);
    EXPECT_EQ(frame_hash(f.color), frame_hash(e.shown[shown].derived)) << "frame " << shown;
    ++shown;
  }
  EXPECT_EQ(shown, e.shown.size());
}

double lowest_psnr(const ModelRenderer& r, const std::vector<Camera>& cams, const Encoded& e) {
  double lowest = INFINITY;
  for (size_t k = 0; k < e.shown.size(); ++k)
    lowest =
        std::min(lowest, psnr_rgb(e.shown[k].derived, full_render(r, cams[e.display_index[k]])));
  return lowest;
}

size_t total_bytes(const Encoded& e) {
  return e.file.size();
}

// The mean PSNR over the displayed frames that are not exact (bench/stream_summary.py's).
double mean_psnr(const ModelRenderer& r, const std::vector<Camera>& cams, const Encoded& e) {
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < e.shown.size(); ++k) {
    const double p = psnr_rgb(e.shown[k].derived, full_render(r, cams[e.display_index[k]]));
    if (std::isfinite(p)) {
      sum += p;
      ++n;
    }
  }
  return n > 0 ? sum / n : INFINITY;
}

class RateControlStream : public ::testing::TestWithParam<int> {};

TEST_P(RateControlStream, MeetsAReachableTargetAndALowerOneCostsLess) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 9, 1.5);
  RateControlConfig high, low;
  high.references = low.references = GetParam();
  high.initial_window = low.initial_window = 4;
  high.target_psnr = 30.0;
  low.target_psnr = 22.0;  // P-frames of this aliased scene are at 24-27 dB
  const Encoded h = encode(renderer, cams, high), l = encode(renderer, cams, low);
  ASSERT_EQ(h.shown.size(), cams.size());
  ASSERT_EQ(l.shown.size(), cams.size());
  EXPECT_GE(lowest_psnr(*renderer, cams, h), high.target_psnr);
  EXPECT_GE(lowest_psnr(*renderer, cams, l), low.target_psnr);
  EXPECT_EQ(h.counts.below_target, 0u);
  EXPECT_LT(total_bytes(l), total_bytes(h));
  EXPECT_LT(l.references, h.references);
  EXPECT_GT(h.counts.sample_pixels, 0u);
  expect_decodes_bit_exact(h);
  expect_decodes_bit_exact(l);
}

TEST_P(RateControlStream, KeepsABudgetAndALargerOneBuysReferences) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 9, 1.5);
  RateControlConfig tight, loose;
  tight.references = loose.references = GetParam();
  // Frame 0 alone (a lossless I-frame of this scene) is some 20 kbit: the buckets hold it.
  tight.bits_per_frame = 8000;
  loose.bits_per_frame = 40000;
  tight.bucket_bits = loose.bucket_bits = 60000;
  const Encoded t = encode(renderer, cams, tight), l = encode(renderer, cams, loose);
  // Two references: the path's last window ends on its last frame, whatever it costs.
  EXPECT_LE(t.counts.over_budget, GetParam() == 1 ? 0u : 1u);
  EXPECT_LE(8.0 * double(total_bytes(t) - 80),
            tight.bucket_bits + tight.bits_per_frame * double(cams.size()));
  EXPECT_LT(t.references, l.references);
  EXPECT_LT(total_bytes(t), total_bytes(l));
  expect_decodes_bit_exact(t);
  expect_decodes_bit_exact(l);
}

TEST_P(RateControlStream, MeetsAMeanTargetAndALowerOneCostsLess) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 20, 1.0);
  RateControlConfig high, low;
  high.references = low.references = GetParam();
  high.initial_window = low.initial_window = 3;
  // near 2: references and their copies are not exact, so they count in the mean (at about
  // 45 dB, against P-frames at 24-27 dB).
  high.target_mean_psnr = 32.0;
  low.target_mean_psnr = 27.0;
  const Encoded h = encode(renderer, cams, high, 2), l = encode(renderer, cams, low, 2);
  ASSERT_EQ(h.shown.size(), cams.size());
  ASSERT_EQ(l.shown.size(), cams.size());
  const double mh = mean_psnr(*renderer, cams, h), ml = mean_psnr(*renderer, cams, l);
  EXPECT_GE(mh, high.target_mean_psnr);
  EXPECT_GE(ml, low.target_mean_psnr);
  EXPECT_EQ(h.counts.below_target, 0u);
  EXPECT_LT(total_bytes(l), total_bytes(h));
  EXPECT_LT(l.references, h.references);
  expect_decodes_bit_exact(h);
  expect_decodes_bit_exact(l);
  // With a per-frame floor as well (the low stream's worst frames are under it): both hold.
  RateControlConfig both = low;
  both.target_psnr = 25.0;
  const Encoded b = encode(renderer, cams, both, 2);
  EXPECT_GE(lowest_psnr(*renderer, cams, b), both.target_psnr);
  EXPECT_GE(mean_psnr(*renderer, cams, b), both.target_mean_psnr);
  EXPECT_GT(b.references, l.references);
  expect_decodes_bit_exact(b);
}

// At the same value, a mean target lets frames under it through where a floor does not: it
// never needs more references, and here fewer.
TEST_P(RateControlStream, AMeanTargetNeedsFewerReferencesThanTheSameFloor) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 12, 1.0);
  RateControlConfig floor, mean;
  floor.references = mean.references = GetParam();
  floor.initial_window = mean.initial_window = 3;
  floor.target_psnr = 27.0;
  mean.target_mean_psnr = 27.0;
  const Encoded f = encode(renderer, cams, floor, 2), m = encode(renderer, cams, mean, 2);
  EXPECT_LT(m.references, f.references);
  EXPECT_LT(total_bytes(m), total_bytes(f));
  EXPECT_GE(mean_psnr(*renderer, cams, m), mean.target_mean_psnr);
  expect_decodes_bit_exact(m);
}

INSTANTIATE_TEST_SUITE_P(References, RateControlStream, ::testing::Values(1, 2));

}  // namespace
}  // namespace ibrac
