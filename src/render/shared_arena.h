// SharedArena: one TBB arena on which a process runs both renderers, R_M (render_pixels(),
// which uses TBB's parallel loops) and R_I (through the TaskRunner it hands to the encoder).
// Without it, every encoder running at once would start a thread per core for each R_I call
// beside TBB's own pool: up to cores^2 runnable threads under load. In the arena, however many
// encoders run, at most `threads` threads do work (docs/architecture.md, "Threads").
#pragma once

#include <tbb/task_arena.h>

#include <functional>

#include "base/task_runner.h"

namespace ibrac {

class SharedArena {
 public:
  // threads: the arena's concurrency; 0: all cores.
  explicit SharedArena(int threads = 0);
  SharedArena(const SharedArena&) = delete;
  SharedArena& operator=(const SharedArena&) = delete;

  // Runs fn inside the arena and returns when it has: the TBB loops fn starts (R_M) run on the
  // arena's threads. Callable from any number of threads at once; a caller that finds no free
  // slot waits while the arena's threads run fn.
  void execute(const std::function<void()>& fn);

  // A TaskRunner whose tasks run on this arena (the arena must outlive it).
  TaskRunner runner();

  int concurrency() const { return arena_.max_concurrency(); }

 private:
  tbb::task_arena arena_;
};

}  // namespace ibrac
