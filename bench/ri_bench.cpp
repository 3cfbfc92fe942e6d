// R_I's cost, checkasm style: the plain walk and the fast path (kHierarchical), timed by the same
// harness on the same frames (they are tested equal pixel for pixel in classification_test.cpp
// and epipolar_walk_test.cpp). Reports the cost per pixel and per pixel per core (issue 10's
// target: 10 ns at 2 degrees, 512x512), the paper's a*sqrt(n) of Table 2, for the built-in
// scenes at several camera steps from the reference. On a shared machine, count instructions
// instead (docs/results.md): valgrind --tool=callgrind ibrac_ri_bench
// --benchmark_filter='BM_Extract/0/2/1/1/' --benchmark_min_time=0.01, inclusive cost of extract.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>

#include "decoder/epipolar_walk.h"
#include "encoder/encoder.h"
#include "mesh/mesh_scene.h"
#include "scene/camera_path.h"
#include "scene/render_settings.h"
#include "volume/volume_scene.h"

namespace {

using namespace ibrac;

struct Setup {
  Reference ref;
  WalkParams params;
  Camera cam;
};

const Setup& setup(int scene, int degrees) {
  static std::map<std::pair<int, int>, Setup> cache;
  auto key = std::make_pair(scene, degrees);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  RenderSettings s = settings_for_quality(Quality::kFast);
  auto r = scene == 0 ? make_builtin_volume(s.volume) : make_builtin_mesh(s.mesh);
  PathSpec spec;
  spec.frames = degrees + 1;
  spec.step_degrees = 1.0;
  auto cams = make_camera_path(spec, r->bounds(), 512, 512);
  Setup st;
  st.params = {stream_bounds(r->bounds()), kDefaultTolerance, r->background()};
  st.ref = render_reference(*r, (*cams)[0], st.params, 0);
  st.cam = (*cams)[static_cast<size_t>(degrees)];
  return cache.emplace(key, std::move(st)).first->second;
}

void BM_Extract(benchmark::State& state) {
  const Setup& s = setup(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const Traversal t = state.range(2) ? Traversal::kHierarchical : Traversal::kPlain;
  const int threads = static_cast<int>(state.range(3));
  Extraction ex;
  for (auto _ : state) {
    extract(s.ref, s.params, s.cam, threads, &ex, t);
    benchmark::DoNotOptimize(ex.color.pixels.data());
  }
  const double pixels = 512.0 * 512.0;
  // Seconds per pixel, printed with an SI prefix (ns), and per pixel per core (times the
  // threads: issue 10's figure, which is 1 thread's per_pixel when the cores are free).
  state.counters["per_pixel"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * pixels,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
  state.counters["per_pixel_core"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * pixels / threads,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
  state.SetLabel(std::string(state.range(0) == 0 ? "builtin:volume" : "builtin:mesh") +
                 (t == Traversal::kPlain ? " plain" : " hierarchical"));
}

// scene, degrees from the reference, traversal, threads
BENCHMARK(BM_Extract)
    ->ArgsProduct({{0, 1}, {2, 10, 30}, {0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
