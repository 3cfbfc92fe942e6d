// f(M), the model renderer's cost per pixel (paper Eq. 1 and Table 2): full frames rendered
// from default_camera, reported as the counter `us_per_pixel` (microseconds of wall-clock time
// per pixel), and `us_per_covered_pixel` (the same time over the pixels that show the scene).
//
// By default the renderer runs on ONE thread (IBRAC_THREADS=N to change) and is timed by CPU
// time, so that f(M) is a per-core cost that other processes do not inflate, comparable with the
// image-based renderer's per-pixel cost a*sqrt(n) however many cores the machine has. Scenes:
// builtin:volume and builtin:mesh always; brainsmall.den and the dragon's four levels of detail
// when they are in the data folder ($IBRAC_DATA, else the repository's data/, filled by
// scripts/get-data); missing files are skipped silently.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "render/model_renderer.h"
#include "scene/camera_path.h"
#include "scene/render_settings.h"
#include "scene/scene.h"

namespace ibrac {
namespace {

constexpr int kWidth = 256, kHeight = 256;

std::string data_dir() {
  const char* env = std::getenv("IBRAC_DATA");
  return env && *env ? env : std::string(IBRAC_SOURCE_DIR) + "/data";
}

int thread_count() {
  const char* env = std::getenv("IBRAC_THREADS");
  const int n = env ? std::atoi(env) : 1;
  return n > 0 ? n : 1;
}

// Scenes are loaded once per (spec, quality), outside the timed loop.
const Scene* cached_scene(const std::string& spec, Quality quality, std::string* error) {
  static std::map<std::pair<std::string, Quality>, std::unique_ptr<Scene>> cache;
  auto& slot = cache[{spec, quality}];
  if (!slot) {
    SceneOptions options;
    options.render = settings_for_quality(quality);
    StatusOr<Scene> scene = load_scene(spec, options);
    if (!scene.ok()) {
      *error = scene.status().message();
      return nullptr;
    }
    slot = std::make_unique<Scene>(std::move(scene).value());
  }
  return slot.get();
}

void render_full_frame(benchmark::State& state, const std::string& spec, Quality quality) {
  std::string error;
  const Scene* scene = cached_scene(spec, quality, &error);
  if (!scene) {
    state.SkipWithError(error.c_str());
    return;
  }
  const Camera camera = default_camera(scene->renderer->bounds(), kWidth, kHeight);
  ColorImage color;
  DepthImage depth;
  for (auto _ : state) {
    render_frame(*scene->renderer, camera, &color, &depth);
    benchmark::DoNotOptimize(color.pixels.data());
  }
  const double pixels = double(kWidth) * kHeight;
  // time / (iterations * pixels * 1e-6) = microseconds per pixel.
  state.counters["us_per_pixel"] = benchmark::Counter(
      pixels * 1e-6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  // Most pixels an encoder sends back to R_M show the scene; background pixels are cheap (the
  // ray misses the box). So also report the cost per pixel that shows something.
  size_t hits = 0;
  for (float d : depth.pixels) hits += d != kBackgroundDepth;
  state.counters["covered"] = double(hits) / pixels;
  state.counters["us_per_covered_pixel"] = benchmark::Counter(
      std::max<double>(hits, 1) * 1e-6,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  // The CSV that bench/run_fm.sh parses splits on commas.
  std::string label = scene->renderer->describe();
  for (char& c : label)
    if (c == ',') c = ';';
  state.SetLabel(label);
}

void register_all(int threads) {
  std::vector<std::string> specs = {"builtin:volume", "builtin:mesh"};
  const std::string dir = data_dir();
  for (const char* file : {"brainsmall.den", "dragon_res4.ply.gz", "dragon_res3.ply.gz",
                           "dragon_res2.ply.gz", "dragon.ply.gz"}) {
    const std::string path = dir + "/" + file;
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) specs.push_back(path);
  }
  for (const std::string& spec : specs) {
    const std::string shown =
        spec.rfind("builtin:", 0) == 0 ? spec : std::filesystem::path(spec).filename().string();
    for (const auto& [quality, qname] :
         {std::pair{Quality::kFast, "fast"}, std::pair{Quality::kHigh, "high"}}) {
      const Quality q = quality;
      auto* b = benchmark::RegisterBenchmark(
          ("fm/" + shown + "/" + qname).c_str(),
          [spec, q](benchmark::State& s) { render_full_frame(s, spec, q); });
      b->Unit(benchmark::kMillisecond);
      // One thread: the process's CPU time is the cost, and other processes on the machine
      // do not inflate it. Several threads: only wall-clock time measures them.
      if (threads > 1) b->UseRealTime();
    }
  }
}

}  // namespace
}  // namespace ibrac

int main(int argc, char** argv) {
  const int threads = ibrac::thread_count();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  benchmark::AddCustomContext("threads", std::to_string(threads));
  benchmark::AddCustomContext("frame",
                              std::to_string(ibrac::kWidth) + "x" + std::to_string(ibrac::kHeight));
  ibrac::register_all(threads);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
