// parallel_rows(): runs fn(y_begin, y_end) over [0, height) on up to `threads` std::threads.
// Work is split by rows only; each pixel's result must not depend on the split
// (docs/paper-notes.md: threads may split work across pixels, never change the order of a
// floating-point sum). In a WebAssembly build without pthreads everything runs on the calling
// thread.
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace ibrac {

template <typename Fn>
void parallel_rows(int height, int threads, Fn&& fn) {
#if defined(__EMSCRIPTEN__) && !defined(__EMSCRIPTEN_PTHREADS__)
  threads = 1;
#endif
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, std::max(1, height / 8));
  if (threads <= 1) {
    fn(0, height);
    return;
  }
  // Interleaved bands of 8 rows balance uneven rows (a silhouette costs more than empty sky).
  constexpr int kBand = 8;
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (int y0 = t * kBand; y0 < height; y0 += threads * kBand)
        fn(y0, std::min(height, y0 + kBand));
    });
  }
  for (auto& th : pool) th.join();
}

}  // namespace ibrac
