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

std::shared_ptr<FairScheduler::Lane> FairScheduler::add_background_lane(
    const std::shared_ptr<Lane>& account) {
  auto lane = std::make_shared<Lane>();
  lane->account = account;
  return lane;
}

void FairScheduler::make_ready(Lane& lane) {
  // A lane that had nothing to do comes back at the clock: time spent idle is not credit.
  Lane& books = lane.books();
  books.vtime = std::max(books.vtime, vclock_);
  if (lane.account) books.band_lead = 0;  // a new reference: the turns start even
  lane.ready_seq = ready_seq_++;
}

void FairScheduler::submit(const std::shared_ptr<Lane>& lane, bool starting, Job job,
                           bool speculative) {
  submit(lane, starting, std::move(job),
         speculative ? std::make_shared<const std::atomic<bool>>(true) : nullptr);
}

void FairScheduler::submit(const std::shared_ptr<Lane>& lane, bool starting, Job job,
                           std::shared_ptr<const std::atomic<bool>> speculative) {
  {
    std::lock_guard lock(mu_);
    if (stopping_) return;  // the job is destroyed outside the lock, at the end of this call
    const std::shared_ptr<Lane>& target = starting ? start_lane_ : lane;
    if (target->queue.empty() && target->running == 0) make_ready(*target);
    target->queue.push_back({lane.get(), std::move(job), std::move(speculative)});
    if (!target->active) {
      target->active = true;
      active_.push_back(target);
    }
  }
  wake_.notify_one();
}

void FairScheduler::charge(const std::shared_ptr<Lane>& lane, double cost) {
  std::lock_guard lock(mu_);
  if (cost > 0) lane->books().vtime += cost;
}

bool FairScheduler::others_waiting(const std::shared_ptr<Lane>& lane) {
  std::lock_guard lock(mu_);
  const Lane* books = &lane->books();
  for (const auto& l : active_) {
    for (const Entry& e : l->queue) {
      // A speculative job is no demand; a start-lane job is its session's.
      const Lane& of = l == start_lane_ ? e.owner->books() : l->books();
      if (&of != books && !e.is_speculative()) return true;
    }
  }
  return false;
}

double FairScheduler::virtual_time(const std::shared_ptr<Lane>& lane) {
  std::lock_guard lock(mu_);
  return lane->books().vtime;
}

double FairScheduler::clock() {
  std::lock_guard lock(mu_);
  return vclock_;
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
  // Whether `a` goes before `b`: the lower virtual time, then the lane ready first; of a
  // session's own lane and its background lane, the one that has had less of the session's
  // work (a reference in bands neither stalls the frames nor starves).
  const auto before = [](Lane* a, Lane* b) {
    if (&a->books() == &b->books()) {
      // The session's own lane while its bands have had more of its work, else the bands.
      const bool a_own = a->account == nullptr;
      return a->books().band_lead >= 0 ? a_own : !a_own;
    }
    const double va = a->books().vtime, vb = b->books().vtime;
    if (va != vb) return va < vb;
    return a->ready_seq < b->ready_seq;
  };
  for (const bool speculative : {false, true}) {
    for (size_t i = 0; i < active_.size(); ++i) {
      Lane* l = active_[i].get();
      if (l->running >= l->max_running || l->queue.empty()) continue;
      if (l->queue.front().is_speculative() != speculative) continue;
      if (l->account && l->account->running > 0) continue;  // yields to the session's frame
      if (!best || before(l, best)) {
        best = l;
        best_index = i;
      }
    }
    if (best) break;
  }
  if (!best) return false;
  *lane = active_[best_index];
  *entry = std::move(best->queue.front());
  best->queue.pop_front();
  ++best->running;
  vclock_ = std::max(vclock_, best->books().vtime);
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
      lane->books().vtime += cost;
      lane->books().band_lead += lane->account ? cost : -cost;
    }
    if (!lane->queue.empty()) lane->ready_seq = ready_seq_++;
    if (lane->queue.empty() && lane->running == 0) {
      lane->active = false;
      std::erase(active_, lane);
    }
    // The lane's next job, or a background job that waited for this one, may start now.
    if (!active_.empty()) wake_.notify_all();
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
