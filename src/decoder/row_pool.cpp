#include "decoder/row_pool.h"

namespace ibrac {

RowPool::RowPool(int threads) {
  workers_.reserve(threads > 1 ? static_cast<size_t>(threads - 1) : 0);
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work(); });
}

RowPool::~RowPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void RowPool::claim(const std::function<void(int)>& task, int count) {
  for (int i = next_.fetch_add(1, std::memory_order_relaxed); i < count;
       i = next_.fetch_add(1, std::memory_order_relaxed))
    task(i);
}

void RowPool::run(int count, const std::function<void(int)>& task) {
  if (count <= 0) return;
  if (workers_.empty() || count == 1) {
    for (int i = 0; i < count; ++i) task(i);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    task_ = &task;
    count_ = count;
    next_.store(0, std::memory_order_relaxed);
    open_ = true;
    ++job_;
  }
  wake_.notify_all();
  claim(task, count);
  // Every task is claimed. Close the job so that a worker waking only now stays out of it, and
  // wait for those inside to finish the tasks they claimed.
  std::unique_lock<std::mutex> lock(mu_);
  open_ = false;
  idle_.wait(lock, [this] { return in_job_ == 0; });
  task_ = nullptr;
}

void RowPool::work() {
  uint64_t seen = 0;
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || (open_ && job_ != seen); });
    if (stop_) return;
    seen = job_;
    const std::function<void(int)>& task = *task_;
    const int count = count_;
    ++in_job_;
    lock.unlock();
    claim(task, count);
    lock.lock();
    if (--in_job_ == 0) idle_.notify_one();
  }
}

std::unique_ptr<RowPool> make_decode_pool(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::thread::hardware_concurrency());
  if (threads <= 1) return nullptr;
  return std::make_unique<RowPool>(threads);
}

}  // namespace ibrac
