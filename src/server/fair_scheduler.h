// FairScheduler: the worker threads that encode the server's frames, shared fairly between
// sessions (docs/security.md section 8).
//
// A plain first-come first-served pool let every session have one job in the queue at a time,
// which is fair in frames, not in work: a new session's first frame is a full render (about five
// P-frames' work), so clients that connect, take their first frame and vanish, over and over,
// took a quarter of the render time from the sessions that stayed (bench-load: their frame
// rate fell to about half). Here each session has a lane with a virtual time, the render work
// its jobs have used; the next job to run is the one of the ready lane with the least, as in
// Linux's CFS. A lane that was idle (its client had the frame and had not asked again) comes
// back at the scheduler's clock, so waiting does not bank credit.
//
// Sessions that have not had their first frame share one lane, the start lane, weighted as a
// quarter of the busy sessions (at least one): however many connections arrive, together they
// get at most a quarter of the render time while the running sessions are busy (one session's
// share when there are few), and everything when they are not. A connection flood then delays
// newcomers, not the sessions already streaming. The start lane may use every thread at once,
// so that a burst of newcomers to an idle server is served at its full speed.
//
// What a job costs is what it says it cost: each job returns its charge (the server's unit is
// render work, pixels ray-cast and warped: server/render_charge.h), not the wall time it took.
// Wall time made a session pay for time the machine gave to other processes or to the other
// sessions' encodes running beside it on the shared arena (bench-load on a loaded machine:
// frames per client spread to 55-86), and a job's own thread's CPU clock misses the arena
// threads that do most of its work. Work done for a lane outside the scheduler (a reference
// rendered in the background) is added with charge().
//
// A session's background work (the references rendered off its critical path, in row bands:
// server/background_references.h) has a lane of its own that runs beside the session's frames
// but on the session's account: its jobs are picked by, and charged to, the session's virtual
// time, so that eight sessions rendering references share the cores as they share the frames
// (issue 10: before this, every session's references queued on one low-priority thread, and on
// a busy server they came so late that the P-frames from the old reference cost twice the work;
// docs/results.md, session 9). A background job never starts while a job of its session's own
// lane runs (the band yields to the P-frame the client waits for); when both have a job ready
// they take turns by work, half the session's each (had the frames gone first, or the turns
// been by jobs, a busy session's bands would never have finished: measured, session 9). A
// speculative job (a reference ahead of the motion) starts only when no
// other job can: no reference ahead while another session's needed one waits. Whether a job is
// speculative is read at every pick, not when it was queued: a reference asked for ahead that
// the session comes to need (the camera got there first) competes as a needed one from then on
// (until session 10 its queued band stayed speculative, and on a busy server, where some other
// job can always start, never ran: two of eight sessions never finished their references).
//
// Thread-safe; jobs run on the scheduler's threads, never inside a lock.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace ibrac::server {

class FairScheduler {
 public:
  // Runs the job and returns its cost, >= 0, in the caller's unit of work.
  using Job = std::function<double()>;

  struct Lane;  // per session; opaque

  // threads >= 1.
  explicit FairScheduler(int threads);
  // Drops the queued jobs, waits for the running ones, joins the threads.
  ~FairScheduler();
  FairScheduler(const FairScheduler&) = delete;
  FairScheduler& operator=(const FairScheduler&) = delete;

  // A lane for one session, kept as long as the session lives.
  std::shared_ptr<Lane> add_lane();
  // A lane for the background work of the session whose lane is `account` (see above).
  std::shared_ptr<Lane> add_background_lane(const std::shared_ptr<Lane>& account);

  // Queues `job` for `lane`; with `starting`, in the shared start lane instead (the session's
  // first frame). Jobs of one lane run one at a time, in the order queued.
  // `speculative`: the job runs only when no other job of any lane can start.
  void submit(const std::shared_ptr<Lane>& lane, bool starting, Job job, bool speculative = false);
  // The same, speculative while `*speculative` reads true (read at every pick; null: never).
  void submit(const std::shared_ptr<Lane>& lane, bool starting, Job job,
              std::shared_ptr<const std::atomic<bool>> speculative);

  // Adds `cost` to what `lane` has used, as if one of its jobs had cost that much more.
  void charge(const std::shared_ptr<Lane>& lane, double cost);

  // Whether a job of another session than `lane`'s (its own and background lanes are one
  // session), or a new session's first frame, is queued and has not started, speculative ones
  // aside: then no core is spare.
  bool others_waiting(const std::shared_ptr<Lane>& lane);

  // For the log: the virtual time `lane`'s jobs are picked by (a background lane's is its
  // session's), and the scheduler's clock, where idle lanes come back.
  double virtual_time(const std::shared_ptr<Lane>& lane);
  double clock();

  // Drops the jobs `lane` has queued (in its own lane or the start lane) that have not started:
  // a session that has closed wastes no render on a client that is gone. Returns how many.
  int cancel(const std::shared_ptr<Lane>& lane);

  // Drops every queued job and joins the threads once the running ones end; submit() after
  // it drops its job. Called by the destructor; safe to call twice.
  void shutdown();

 private:
  struct Entry {
    Lane* owner;
    Job job;
    std::shared_ptr<const std::atomic<bool>> speculative;  // null: never
    bool is_speculative() const {
      return speculative && speculative->load(std::memory_order_relaxed);
    }
  };
  // The start lane's weight: its virtual time advances by cost / weight.
  static constexpr int kBusySessionsPerStartShare = 3;
  void work();
  bool pick(std::shared_ptr<Lane>* lane, Entry* entry);  // under mu_
  void make_ready(Lane& lane);                           // under mu_

  std::mutex mu_;
  std::condition_variable wake_;
  bool stopping_ = false;
  double vclock_ = 0;       // virtual time of the latest job started: where idle lanes come back
  uint64_t ready_seq_ = 0;  // ties in virtual time go to the lane ready first
  std::shared_ptr<Lane> start_lane_;
  std::vector<std::shared_ptr<Lane>> active_;  // lanes with queued or running jobs
  std::vector<std::thread> threads_;
};

struct FairScheduler::Lane {
  double vtime = 0;  // the work its jobs have used, from where it last came back
  uint64_t ready_seq = 0;
  // A session's lane: how much more work its background lane's jobs have had than its own
  // since the background lane last became ready; the two take turns by it.
  double band_lead = 0;
  int running = 0;      // jobs running now
  int max_running = 1;  // a session's jobs run one at a time; the start lane's on every thread
  bool active = false;  // in active_
  std::deque<Entry> queue;
  // A background lane: the session's lane, whose virtual time it runs on (kept alive here).
  std::shared_ptr<Lane> account;
  // The lane whose virtual time this one's jobs are picked by and charged to.
  Lane& books() { return account ? *account : *this; }
};

}  // namespace ibrac::server
