// parallel_rows(): runs fn(y_begin, y_end) over [0, height) in bands of rows, either on up to
// `threads` plain std::threads (the decoder's default: it is std-only) or as the tasks of an
// injected TaskRunner (base/task_runner.h; the server's shared TBB arena). Work is split by
// rows only; each pixel's result must not depend on the split (docs/bitstream.md section 9:
// threads may split work across pixels, never change the order of a floating-point sum). In a
// WebAssembly build without pthreads the plain split runs on the calling thread.
#pragma once

#include <algorithm>
#include <thread>
#include <utility>
#include <vector>

#include "base/task_runner.h"

namespace ibrac {

// How R_I spreads its rows. An int converts to it (plain threads, 0: all cores), so callers
// that only choose a thread count pass the count.
struct RowRunner {
  int threads = 0;    // plain std::threads when `runner` is empty; 0: all cores
  TaskRunner runner;  // if set: runs the bands, and `threads` is ignored

  RowRunner(int plain_threads = 0) : threads(plain_threads) {}  // NOLINT: implicit by design
  RowRunner(TaskRunner r) : runner(std::move(r)) {}             // NOLINT
};

// Bands of 8 rows: interleaved over plain threads they balance uneven rows (a silhouette costs
// more than empty sky); as a runner's tasks they leave the balancing to the runner.
inline constexpr int kRowBand = 8;

template <typename Fn>
void parallel_rows(int height, const RowRunner& rows, Fn&& fn) {
  if (rows.runner) {
    const int bands = (height + kRowBand - 1) / kRowBand;
    rows.runner(bands, [&](int b) { fn(b * kRowBand, std::min(height, (b + 1) * kRowBand)); });
    return;
  }
  int threads = rows.threads;
#if defined(__EMSCRIPTEN__) && !defined(__EMSCRIPTEN_PTHREADS__)
  threads = 1;
#endif
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, std::max(1, height / kRowBand));
  if (threads <= 1) {
    fn(0, height);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (int y0 = t * kRowBand; y0 < height; y0 += threads * kRowBand)
        fn(y0, std::min(height, y0 + kRowBand));
    });
  }
  for (auto& th : pool) th.join();
}

}  // namespace ibrac
