#include "render/shared_arena.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace ibrac {

SharedArena::SharedArena(int threads)
    : arena_(threads > 0 ? threads : tbb::task_arena::automatic) {}

void SharedArena::execute(const std::function<void()>& fn) {
  arena_.execute(fn);
}

TaskRunner SharedArena::runner() {
  return [this](int count, const std::function<void(int)>& task) {
    // Inside execute() already (the encoder is), this only runs the loop; from outside it
    // enters the arena first.
    arena_.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, count, 1),
                        [&](const tbb::blocked_range<int>& r) {
                          for (int i = r.begin(); i < r.end(); ++i) task(i);
                        });
    });
  };
}

}  // namespace ibrac
