#include "server/fair_scheduler.h"

#include <algorithm>

namespace ibrac::server {

FairScheduler::FairScheduler(int threads) : start_lane_(std::make_shared<Lane>()) {
  start_lane_->max_running = std::max(1, threads);
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { work(); });
}

FairScheduler::~FairScheduler() {
  shutdown();
}

std::shared_ptr<FairScheduler::Lane> FairScheduler::add_lane() {
  return std::make_shared<Lane>();
}

void FairScheduler::make_ready(Lane& lane) {
  // A lane that had nothing to do comes back at the clock: time spent idle is not credit.
  lane.vtime = std::max(lane.vtime, vclock_);
  lane.ready_seq = ready_seq_++;
}

void FairScheduler::submit(const std::shared_ptr<Lane>& lane, bool starting, Job job) {
  {
    std::lock_guard lock(mu_);
    if (stopping_) return;  // the job is destroyed outside the lock, at the end of this call
    const std::shared_ptr<Lane>& target = starting ? start_lane_ : lane;
    if (target->queue.empty() && target->running == 0) make_ready(*target);
    target->queue.push_back({lane.get(), std::move(job)});
    if (!target->active) {
      target->active = true;
      active_.push_back(target);
    }
  }
  wake_.notify_one();
}

void FairScheduler::charge(const std::shared_ptr<Lane>& lane, double cost) {
  std::lock_guard lock(mu_);
  if (cost > 0) lane->vtime += cost;
}

int FairScheduler::cancel(const std::shared_ptr<Lane>& lane) {
  std::vector<Job> dropped;  // destroyed after the lock: a job may hold the last session ref
  {
    std::lock_guard lock(mu_);
    for (Lane* l : {lane.get(), start_lane_.get()}) {
      for (auto it = l->queue.begin(); it != l->queue.end();) {
        if (it->owner == lane.get()) {
          dropped.push_back(std::move(it->job));
          it = l->queue.erase(it);
        } else {
          ++it;
        }
      }
      if (l->active && l->queue.empty() && l->running == 0) {
        l->active = false;
        std::erase_if(active_, [l](const std::shared_ptr<Lane>& a) { return a.get() == l; });
      }
    }
  }
  return static_cast<int>(dropped.size());
}

bool FairScheduler::pick(std::shared_ptr<Lane>* lane, Entry* entry) {
  Lane* best = nullptr;
  size_t best_index = 0;
  for (size_t i = 0; i < active_.size(); ++i) {
    Lane* l = active_[i].get();
    if (l->running >= l->max_running || l->queue.empty()) continue;
    if (!best || l->vtime < best->vtime ||
        (l->vtime == best->vtime && l->ready_seq < best->ready_seq)) {
      best = l;
      best_index = i;
    }
  }
  if (!best) return false;
  *lane = active_[best_index];
  *entry = std::move(best->queue.front());
  best->queue.pop_front();
  ++best->running;
  vclock_ = std::max(vclock_, best->vtime);
  return true;
}

void FairScheduler::work() {
  std::unique_lock lock(mu_);
  for (;;) {
    std::shared_ptr<Lane> lane;
    Entry entry{};
    wake_.wait(lock, [&] { return stopping_ || pick(&lane, &entry); });
    if (!lane) return;  // stopping, nothing picked
    lock.unlock();
    const double cost = std::max(0.0, entry.job());
    lock.lock();
    --lane->running;
    if (lane == start_lane_) {
      // One share per kBusySessionsPerStartShare sessions with work queued or running.
      const int busy = static_cast<int>(active_.size()) - 1;
      lane->vtime += cost / std::max(1, busy / kBusySessionsPerStartShare);
    } else {
      lane->vtime += cost;
    }
    if (!lane->queue.empty()) {
      lane->ready_seq = ready_seq_++;
      wake_.notify_one();
    } else if (lane->running == 0) {
      lane->active = false;
      std::erase(active_, lane);
    }
    // The job (and the session it holds) goes without the lock held.
    lock.unlock();
    entry.job = nullptr;
    lane.reset();
    lock.lock();
  }
}

void FairScheduler::shutdown() {
  std::vector<Job> dropped;
  {
    std::lock_guard lock(mu_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
    for (auto& l : active_)
      for (Entry& e : l->queue) dropped.push_back(std::move(e.job));
    for (auto& l : active_) l->queue.clear();
  }
  wake_.notify_all();
  dropped.clear();
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

}  // namespace ibrac::server
