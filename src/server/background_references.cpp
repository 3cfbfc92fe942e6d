#include "server/background_references.h"

#include <sys/resource.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>

#include "encoder/encoder.h"

namespace ibrac::server {

BackgroundReferences::BackgroundReferences(int threads, int concurrency)
    : concurrency_(concurrency) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { work(); });
}

BackgroundReferences::~BackgroundReferences() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
    for (auto& t : queue_) t->done = true;
    queue_.clear();
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void BackgroundReferences::submit(std::shared_ptr<Task> task) {
  {
    std::lock_guard lock(mu_);
    if (stopping_) {
      task->done = true;
      return;
    }
    queue_.push_back(std::move(task));
  }
  wake_.notify_one();
}

void BackgroundReferences::work() {
  // Below the encodes clients wait for: the OS runs this thread when a core is spare. A
  // thread's nice value is its own on Linux; failing to set it only costs the priority.
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 5);
  // TBB gives its worker threads to the shared arena of the encodes first.
  tbb::task_arena arena(concurrency_ > 0 ? concurrency_ : tbb::task_arena::automatic, 1,
                        tbb::task_arena::priority::low);
  std::unique_lock lock(mu_);
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    std::shared_ptr<Task> task = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    if (!task->cancel) {
      arena.execute([&] {
        task->reference = render_reference(*task->renderer, task->camera, task->stream,
                                           task->frame_number, &task->cancel);
      });
    }
    task->done.store(true, std::memory_order_release);
    task.reset();  // the renderer may be the last reference to a scene's state
    lock.lock();
  }
}

}  // namespace ibrac::server
