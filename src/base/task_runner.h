// TaskRunner: a way to run independent tasks that the code holding the threads injects. The
// decoder side stays std-only (its default is plain std::threads, decoder/parallel_rows.h); the
// server passes one that runs on its shared TBB arena (render/shared_arena.h), so that R_I and
// R_M share the same threads instead of each starting their own.
#pragma once

#include <functional>

namespace ibrac {

// run(count, task) calls task(0) .. task(count - 1), each exactly once, in any order and on any
// threads, and returns when all of them have returned.
using TaskRunner = std::function<void(int count, const std::function<void(int)>& task)>;

}  // namespace ibrac
