// RowPool: a fixed set of threads, started once, that runs a TaskRunner's tasks
// (base/task_runner.h). parallel_rows() on plain threads starts and joins its threads on every
// call, which costs little natively; in WebAssembly a thread is a Web Worker, and one started
// per R_I pass would cost a message round trip to the page's runtime each time (and a worker
// that has exited only returns to emscripten's pool once that runtime's event loop runs, which
// a decode in progress never lets it do). The decoder in the page's Worker therefore keeps one
// pool for its lifetime (web/wasm/wasm_api.cpp).
//
// run() blocks the calling thread until every task has returned; the caller runs tasks too, so
// a pool of N threads starts N - 1. Tasks are claimed one at a time from a shared counter, in
// any order: callers must not depend on which thread runs which task (R_I's bands do not: each
// pixel's walk is independent, docs/bitstream.md section 9). Standard library only.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "base/task_runner.h"

namespace ibrac {

class RowPool {
 public:
  // `threads` (at least 1, the caller included) run the tasks of each run().
  explicit RowPool(int threads);
  ~RowPool();
  RowPool(const RowPool&) = delete;
  RowPool& operator=(const RowPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // task(0) .. task(count - 1), each exactly once; returns when all have returned. One run() at
  // a time: the pool serves one caller.
  void run(int count, const std::function<void(int)>& task);

  // A TaskRunner over this pool (for RowRunner / DecoderOptions); valid while the pool lives.
  TaskRunner runner() {
    return [this](int count, const std::function<void(int)>& task) { run(count, task); };
  }

 private:
  void work();
  void claim(const std::function<void(int)>& task, int count);

  std::mutex mu_;
  std::condition_variable wake_;  // workers: a job opened, or stop
  std::condition_variable idle_;  // the caller: the last worker in the job left it
  const std::function<void(int)>* task_ = nullptr;  // the open job's, under mu_
  int count_ = 0;
  bool open_ = false;  // a job is open: workers that wake may join it
  uint64_t job_ = 0;   // the number of the newest job
  int in_job_ = 0;     // workers inside the open job
  bool stop_ = false;
  std::atomic<int> next_{0};  // the next task to claim
  std::vector<std::thread> workers_;
};

// The pool a native decode of `threads` R_I threads (0: all cores) keeps for its whole run, or
// null where one thread runs everything. parallel_rows on plain threads starts and joins its
// threads on every pass; with three passes a P-frame (R_I, the predicted frame's finish, the
// reference's) that cost about a tenth of a two-thread decode of brainsmall.den (docs/results.md,
// "The decoder's threads kept"). The caller keeps the pool alive while the decoder runs.
std::unique_ptr<RowPool> make_decode_pool(int threads);

}  // namespace ibrac
