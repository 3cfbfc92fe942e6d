// What a transfer-function change costs the volume renderer (the page's editor sends one per
// drag step; a scene load pays it once): `tf_change` is VolumeRenderer::with_transfer_function
// alone, `tf_change_first_frame` that plus the first 256 x 256 frame, and `frame` the same frame
// again on a renderer that has rendered before (so the difference of the last two is what the
// change adds to its first frame). The changes alternate between two transfer functions that no
// live renderer holds, so every change builds its own table.
//
// The table itself, checkasm style (the plain construction against the lazy rows, by the same
// harness): `segment_table/plain` builds every entry in one loop, `segment_table/all_rows` a
// fresh table with every row asked for, `segment_table/create` one with none.
//
// The march, checkasm style: `march/scalar`, `march/lanes` and `march/lanes_avx2` trace every
// pixel of the same 256 x 256 frame with each kernel (VolumeRenderer::MarchKernel; the same bits,
// tested), one pixel after the other on this thread.
//
// One thread by default (IBRAC_THREADS=N to change), timed by CPU time, as in fm_bench.cpp.
// Scenes: builtin:volume always; brainsmall.den and ch2.nii.gz when they are in the data folder
// ($IBRAC_DATA, else the repository's data/).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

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
#include "volume/segment_table.h"
#include "volume/transfer_function.h"
#include "volume/volume_renderer.h"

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

const VolumeRenderer* cached_volume(const std::string& spec, std::string* error) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& slot = cache[spec];
  if (!slot) {
    SceneOptions options;
    options.render = settings_for_quality(Quality::kFast);
    StatusOr<Scene> scene = load_scene(spec, options);
    if (!scene.ok()) {
      *error = scene.status().message();
      return nullptr;
    }
    slot = std::make_unique<Scene>(std::move(scene).value());
  }
  const auto* v = dynamic_cast<const VolumeRenderer*>(slot->renderer.get());
  if (!v) *error = spec + " is not a volume";
  return v;
}

enum class Measure { kChange, kChangeFirstFrame, kFrame };

void run(benchmark::State& state, const std::string& spec, Measure measure) {
  std::string error;
  const VolumeRenderer* base = cached_volume(spec, &error);
  if (!base) {
    state.SkipWithError(error.c_str());
    return;
  }
  // The grayscale preset with its opacities scaled by 0.99, 0.98 and 0.97: the first for the
  // frames, the other two for the changes (the scene's own transfer function is none of them).
  TransferFunction tfs[3];
  for (int i = 0; i < 3; ++i) {
    std::vector<TfPoint> points = TransferFunction::preset("grayscale").value().points();
    for (TfPoint& p : points) p.a *= 0.99 - 0.01 * i;
    tfs[i] = TransferFunction::from_points("bench" + std::to_string(i), points).value();
  }
  const Camera camera = default_camera(base->bounds(), kWidth, kHeight);
  ColorImage color;
  DepthImage depth;
  const std::shared_ptr<const VolumeRenderer> warm = base->with_transfer_function(tfs[0]).value();
  render_frame(*warm, camera, &color, &depth);
  int n = 0;
  for (auto _ : state) {
    if (measure == Measure::kFrame) {
      render_frame(*warm, camera, &color, &depth);
    } else {
      // The renderer is dropped at the end of the iteration, before the next change.
      std::shared_ptr<const VolumeRenderer> r =
          base->with_transfer_function(tfs[1 + (n++ & 1)]).value();
      if (measure == Measure::kChangeFirstFrame) render_frame(*r, camera, &color, &depth);
    }
    benchmark::DoNotOptimize(color.pixels.data());
  }
  state.SetLabel(base->describe());
}

void run_march(benchmark::State& state, const std::string& spec,
               VolumeRenderer::MarchKernel kernel) {
  std::string error;
  const VolumeRenderer* r = cached_volume(spec, &error);
  if (!r) {
    state.SkipWithError(error.c_str());
    return;
  }
  if (!r->march_kernel_available(kernel)) {
    state.SkipWithError("kernel not available on this CPU");
    return;
  }
  const Camera camera = default_camera(r->bounds(), kWidth, kHeight);
  for (auto _ : state) {
    float sum = 0;
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) sum += r->trace_with(kernel, camera, x, y).alpha;
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel(r->describe());
}

enum class TableMeasure { kPlain, kAllRows, kCreate };

void run_table(benchmark::State& state, TableMeasure measure) {
  const TransferFunction tf = TransferFunction::preset("mri-brain").value();
  const double step = 2.0 / 256;
  const std::shared_ptr<const SegmentTable> table = SegmentTable::create(tf, step);
  for (auto _ : state) {
    if (measure == TableMeasure::kPlain) {
      std::vector<SegmentTable::Entry> plain = table->build_plain();
      benchmark::DoNotOptimize(plain.data());
    } else {
      std::shared_ptr<const SegmentTable> t = SegmentTable::create(tf, step);
      if (measure == TableMeasure::kAllRows) {
        for (int i = 0; i < SegmentTable::kBins; ++i) benchmark::DoNotOptimize(t->row(i));
      }
    }
  }
}

void register_all(int threads) {
  for (const auto& [measure, name] : {std::pair{TableMeasure::kPlain, "segment_table/plain"},
                                      std::pair{TableMeasure::kAllRows, "segment_table/all_rows"},
                                      std::pair{TableMeasure::kCreate, "segment_table/create"}}) {
    const TableMeasure m = measure;
    benchmark::RegisterBenchmark(name, [m](benchmark::State& s) {
      run_table(s, m);
    })->Unit(benchmark::kMillisecond);
  }
  std::vector<std::string> specs = {"builtin:volume"};
  for (const char* file : {"brainsmall.den", "ch2.nii.gz"}) {
    const std::string path = data_dir() + "/" + file;
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) specs.push_back(path);
  }
  for (const std::string& spec : specs) {
    const std::string shown =
        spec.rfind("builtin:", 0) == 0 ? spec : std::filesystem::path(spec).filename().string();
    for (const auto& [measure, name] :
         {std::pair{Measure::kChange, "tf_change"},
          std::pair{Measure::kChangeFirstFrame, "tf_change_first_frame"},
          std::pair{Measure::kFrame, "frame"}}) {
      const Measure m = measure;
      auto* b = benchmark::RegisterBenchmark((std::string(name) + "/" + shown).c_str(),
                                             [spec, m](benchmark::State& s) { run(s, spec, m); });
      b->Unit(benchmark::kMillisecond);
      if (threads > 1) b->UseRealTime();
    }
    using K = VolumeRenderer::MarchKernel;
    for (const auto& [kernel, name] :
         {std::pair{K::kScalar, "march/scalar"}, std::pair{K::kLanes, "march/lanes"},
          std::pair{K::kLanesAvx2, "march/lanes_avx2"}}) {
      const K k = kernel;
      benchmark::RegisterBenchmark((std::string(name) + "/" + shown).c_str(),
                                   [spec, k](benchmark::State& s) { run_march(s, spec, k); })
          ->Unit(benchmark::kMillisecond);
    }
  }
}

}  // namespace
}  // namespace ibrac

int main(int argc, char** argv) {
  const int threads = ibrac::thread_count();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  benchmark::AddCustomContext("threads", std::to_string(threads));
  ibrac::register_all(threads);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
