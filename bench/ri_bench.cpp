// R_I's cost, checkasm style: the plain walk and the fast path (kHierarchical), timed by the same
// harness on the same frames (they are tested equal pixel for pixel in classification_test.cpp
// and epipolar_walk_test.cpp). Reports the cost per pixel and per pixel per core (issue 10's
// target: 10 ns at 2 degrees, 512x512), the paper's a*sqrt(n) of Table 2, for the built-in
// scenes at several camera steps from the reference. On a shared machine, count instructions
// instead (docs/results.md): valgrind --tool=callgrind ibrac_ri_bench
// --benchmark_filter='BM_Extract/0/2/1/1/2/' --benchmark_min_time=0.01, inclusive cost of
// extract_with_kernel (the last number is the kernel; without it, every kernel runs).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>

#include "decoder/epipolar_walk.h"
#include "decoder/multi_reference.h"
#include "decoder/segment_lanes.h"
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
  const auto kernel = static_cast<SegmentKernel>(state.range(4));
  if (!segment_kernel_available(kernel)) {
    state.SkipWithError("kernel not available on this CPU");
    return;
  }
  Extraction ex;
  for (auto _ : state) {
    extract_with_kernel(kernel, s.ref, s.params, s.cam, threads, &ex, t);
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
  static const char* const kKernelNames[] = {" scalar", " vec2", " vec4", " vec4-generic"};
  state.SetLabel(std::string(state.range(0) == 0 ? "builtin:volume" : "builtin:mesh") +
                 (t == Traversal::kPlain ? " plain" : " hierarchical") +
                 (t == Traversal::kPlain ? "" : kKernelNames[state.range(4)]));
}

// scene, degrees from the reference, traversal, threads, kernel (a SegmentKernel: 0 scalar, 1
// vec2, 2 vec4 = AVX2, 3 vec4-generic = WebAssembly SIMD128's code in SSE2; the plain walk has
// none and runs once, under the best kernel's number). BM_Extract/0/2/1/1/ is every kernel.
void extract_args(benchmark::internal::Benchmark* b) {
  const int best = static_cast<int>(best_segment_kernel());
  for (int scene : {0, 1})
    for (int degrees : {2, 10, 30})
      for (int traversal : {0, 1})
        for (int threads : {1, 2}) {
          if (traversal == 0) {
            b->Args({scene, degrees, traversal, threads, best});
            continue;
          }
          for (int kernel = 0; kernel <= static_cast<int>(SegmentKernel::kVec4Generic); ++kernel)
            b->Args({scene, degrees, traversal, threads, kernel});
        }
}
BENCHMARK(BM_Extract)->Apply(extract_args)->Unit(benchmark::kMillisecond)->UseRealTime();

// Two references (section 6.7, as `ibrac encode --references 2` and serve's second reference):
// the camera `degrees` past the first reference (setup's) and as far before a second one, at
// 2 * degrees, with the best kernel. extract_multi walks each reference from scratch, 6.1's
// clip to the bounds (the same for both) included: the case for sharing that part.
void BM_ExtractMulti(benchmark::State& state) {
  const int scene = static_cast<int>(state.range(0)), degrees = static_cast<int>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const Setup& s = setup(scene, degrees);
  const Setup& far = setup(scene, 2 * degrees);
  // far.cam is the path's frame 2 * degrees: its reference is rendered here once.
  static std::map<std::pair<int, int>, Reference> second;
  auto it = second.find({scene, degrees});
  if (it == second.end()) {
    RenderSettings rs = settings_for_quality(Quality::kFast);
    auto r = scene == 0 ? make_builtin_volume(rs.volume) : make_builtin_mesh(rs.mesh);
    it = second.emplace(std::make_pair(scene, degrees), render_reference(*r, far.cam, s.params, 1))
             .first;
  }
  const Reference* refs[] = {&s.ref, &it->second};
  Extraction ex;
  for (auto _ : state) {
    extract_multi(refs, s.params, s.cam, threads, &ex);
    benchmark::DoNotOptimize(ex.color.pixels.data());
  }
  state.counters["per_pixel"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 512.0 * 512.0,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
  state.SetLabel(std::string(scene == 0 ? "builtin:volume" : "builtin:mesh") + ", 2 references");
}
// scene, degrees from the first reference (the second is as far the other way), threads.
BENCHMARK(BM_ExtractMulti)
    ->ArgsProduct({{0, 1}, {2, 10}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
