// What a version-3 depth coder would buy (issue 9, session 9; docs/results.md, "Whole-stream
// bits"): real references of a path, their depth codes coded with the range coder and the
// signed-value model of version 2 (bitstream.md 5.2) under different predictors and contexts,
// the bytes counted. A measurement only: nothing here is in the stream format.
//   ibrac_depth_coder_bench --scene data/brainsmall.den --size 512x512 --frames 120 --every 6
//       --depth-bits 8,12
#include <CLI/CLI.hpp>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_scene.h"
#include "decoder/intra_codec.h"
#include "decoder/predicted_frame.h"
#include "encoder/encoder.h"
#include "encoder/range_encoder.h"

namespace ibrac {
namespace {

// How the non-background depth code is predicted and in which context its error is coded.
enum class Predictor {
  kMed,       // version 2 (bitstream.md 5.3): MED(W, N, NW), context bucket16(|W-NW| + |N-NW|)
  kPlane,     // W + N - NW (a plane through the three), same contexts
  kMedBias,   // MED plus a JPEG-LS bias per context of the gradients' signs and activity
  kPlaneBias  // the plane plus that bias
};
constexpr std::array<const char*, 4> kPredictorNames = {"med (v2)", "plane", "med+bias",
                                                        "plane+bias"};

int sign3(int d) {
  return d < 0 ? 0 : d == 0 ? 1 : 2;
}

// JPEG-LS-style bias cancellation: the mean error of a context, counts halved at 64.
struct Bias {
  int sum = 0, count = 0;
  int correction() const {
    return count > 0 ? (2 * sum + (sum < 0 ? -count : count)) / (2 * count) : 0;
  }
  void add(int e) {
    sum += e;
    if (++count == 64) {
      sum /= 2;
      count /= 2;
    }
  }
};

// The bytes of `depth` (width x height codes, 0 background) under `predictor`. The background
// bit and the fallbacks where a neighbour is background are version 2's.
size_t depth_bytes(const std::vector<uint16_t>& depth, int width, int height, uint32_t max_code,
                   Predictor predictor) {
  RangeEncoder rc;
  if (predictor == Predictor::kMed) {
    std::vector<uint16_t> copy = depth;
    (void)code_depth(rc, width, height, max_code, copy.data());
    return rc.finish().size();
  }
  const bool with_bias = predictor == Predictor::kMedBias || predictor == Predictor::kPlaneBias;
  const bool plane = predictor == Predictor::kPlane || predictor == Predictor::kPlaneBias;
  Prob background[3];
  // Contexts: the activity bucket (6) x, with the bias, the signs of N-NW and W-NW (9).
  std::vector<SignedModel> models(kActivityBuckets * 9);
  std::vector<Bias> bias(kActivityBuckets * 9);
  bool corrupt = false;
  int last = 32768;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const int dw = x > 0 ? depth[i - 1] : 0, dn = y > 0 ? depth[i - width] : 0;
      const int dnw = x > 0 && y > 0 ? depth[i - width - 1] : 0;
      const int bg_ctx = (x > 0 && dw == 0) + (y > 0 && dn == 0);
      rc.bit(background[bg_ctx], depth[i] == 0 ? 1 : 0);
      if (depth[i] == 0) continue;
      int pred = 0, ctx = 0;
      if (dw && dn && dnw) {
        pred = plane ? dw + dn - dnw : med_predict(dw, dn, dnw);
        ctx = depth_activity_bucket(std::abs(dw - dnw) + std::abs(dn - dnw));
        if (with_bias) ctx = ctx * 9 + sign3(dn - dnw) * 3 + sign3(dw - dnw);
      } else {
        pred = dw ? dw : dn ? dn : last;
      }
      if (with_bias) pred += bias[ctx].correction();
      pred = std::clamp(pred, 1, static_cast<int>(max_code));
      const int e = static_cast<int>(depth[i]) - pred;
      code_signed(rc, models[ctx], e, &corrupt);
      if (with_bias) bias[ctx].add(e);
      last = depth[i];
    }
  return rc.finish().size();
}

int run(int argc, char** argv) {
  CLI::App app{"Depth codes of real references under other predictors (a measurement)"};
  std::string scene = "data/brainsmall.den", size = "512x512", bits_list = "8,12", path = "orbit";
  int frames = 120, every = 6;
  app.add_option("--scene", scene);
  app.add_option("--size", size);
  app.add_option("--path", path);
  app.add_option("--frames", frames);
  app.add_option("--every", every, "Every K-th camera of the path is a reference");
  app.add_option("--depth-bits", bits_list);
  CLI11_PARSE(app, argc, argv);
  int width = 0, height = 0;
  if (std::sscanf(size.c_str(), "%dx%d", &width, &height) != 2) {
    std::fprintf(stderr, "--size: WxH\n");
    return 2;
  }
  PathSpec spec;
  spec.frames = frames;
  spec.kind = path;
  auto loaded = load_bench_scene(scene, "high", spec, width, height, [](RenderSettings*) {});
  if (!loaded.ok()) {
    std::fprintf(stderr, "%s\n", loaded.status().message().c_str());
    return 1;
  }
  std::printf("depth_bits,references,pixels_with_depth_mean,intra_bytes_near4_mean");
  for (const char* n : kPredictorNames) std::printf(",%s", n);
  std::printf("\n");
  std::stringstream list(bits_list);
  for (std::string item; std::getline(list, item, ',');) {
    const int bits = std::stoi(item);
    EncoderConfig config;
    config.depth_bits = bits;
    auto enc = Encoder::create(loaded->renderer, width, height, config);
    if (!enc.ok()) {
      std::fprintf(stderr, "%s\n", enc.status().message().c_str());
      return 1;
    }
    const WalkParams params = walk_params_of((*enc)->header());
    const uint32_t max_code = (1u << bits) - 1u;
    std::array<double, 4> sums{};
    double with_depth = 0, intra = 0;
    int refs = 0;
    for (size_t f = 0; f < loaded->cameras.size(); f += static_cast<size_t>(every)) {
      Reference ref =
          render_reference(*loaded->renderer, loaded->cameras[f], params, static_cast<uint32_t>(f));
      for (int p = 0; p < 4; ++p)
        sums[p] += static_cast<double>(
            depth_bytes(ref.depth_code, width, height, max_code, static_cast<Predictor>(p)));
      for (uint16_t c : ref.depth_code) with_depth += c != 0;
      RangeEncoder rc;
      std::vector<uint16_t> codes = ref.depth_code;
      (void)code_intra(rc, width, height, max_code, codes.data(), ref.color.pixels.data(), 4);
      intra += static_cast<double>(rc.finish().size());
      ++refs;
    }
    std::printf("%d,%d,%.0f,%.0f", bits, refs, with_depth / refs, intra / refs);
    for (double s : sums) std::printf(",%.0f", s / refs);
    std::printf("\n");
  }
  return 0;
}

}  // namespace
}  // namespace ibrac

int main(int argc, char** argv) {
  return ibrac::run(argc, argv);
}
