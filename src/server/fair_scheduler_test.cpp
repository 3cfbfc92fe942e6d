// FairScheduler on one thread, with jobs that say what they cost, so that which job runs next
// is decided by the virtual times alone and every run is the same.
#include "server/fair_scheduler.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <map>
#include <string>
#include <thread>

namespace ibrac::server {
namespace {

// Jobs that cost a fixed amount of fake time and queue their lane's next job when they end,
// as a busy session does, until `total` jobs have run; `ran` counts per name.
struct Bench {
  std::mutex mu;
  std::map<std::string, int> ran;
  std::vector<std::string> order;
  int total = 0;
  std::promise<void> done;

  void job(FairScheduler& s, std::shared_ptr<FairScheduler::Lane> lane, std::string name,
           double cost, bool again, bool starting) {
    s.submit(lane, starting, [this, &s, lane, name, cost, again] {
      bool finished;
      {
        std::lock_guard lock(mu);
        if (static_cast<int>(order.size()) >= total) return 0.0;  // the other lanes' last jobs
        ++ran[name];
        order.push_back(name);
        finished = static_cast<int>(order.size()) == total;
      }
      if (finished) done.set_value();
      if (again && !finished) job(s, lane, name, cost, true, false);
      return cost;
    });
  }
};

// The first job holds the only thread until the test has queued everything.
std::shared_ptr<std::promise<void>> hold(FairScheduler& s) {
  auto gate = std::make_shared<std::promise<void>>();
  auto started = std::make_shared<std::promise<void>>();
  s.submit(s.add_lane(), false, [gate, started] {
    started->set_value();
    gate->get_future().wait();
    return 0.0;
  });
  started->get_future().wait();
  return gate;
}

TEST(FairScheduler, SharesWorkNotJobs) {
  Bench b;
  b.total = 110;
  FairScheduler s(1);
  auto gate = hold(s);
  b.job(s, s.add_lane(), "heavy", 10, true, false);
  b.job(s, s.add_lane(), "light", 1, true, false);
  gate->set_value();
  b.done.get_future().wait();
  s.shutdown();
  // Equal time: ten light jobs for each heavy one (100 + 10 of 110).
  EXPECT_EQ(b.ran["light"], 100);
  EXPECT_EQ(b.ran["heavy"], 10);
}

// The charge is what a job reports, whatever time it took: a job that took long because the
// machine was busy elsewhere costs its lane no more. Here both lanes' jobs take the same time
// (none), but one reports twice the work: it gets half the jobs.
TEST(FairScheduler, ChargesTheCostJobsReport) {
  Bench b;
  b.total = 90;
  FairScheduler s(1);
  auto gate = hold(s);
  b.job(s, s.add_lane(), "double", 2, true, false);
  b.job(s, s.add_lane(), "single", 1, true, false);
  gate->set_value();
  b.done.get_future().wait();
  s.shutdown();
  EXPECT_EQ(b.ran["single"], 60);
  EXPECT_EQ(b.ran["double"], 30);
}

// Work done for a lane elsewhere (a reference rendered in the background) counts as its own:
// a lane charged 30 units lets an equal lane run 30 jobs of cost 1 before it runs again.
TEST(FairScheduler, ChargeAddsWorkDoneOutsideTheScheduler) {
  Bench b;
  b.total = 40;
  FairScheduler s(1);
  auto gate = hold(s);
  auto charged = s.add_lane();
  b.job(s, charged, "charged", 1, true, false);
  b.job(s, s.add_lane(), "plain", 1, true, false);
  s.charge(charged, 30);
  gate->set_value();
  b.done.get_future().wait();
  s.shutdown();
  EXPECT_EQ(b.ran["plain"], 35);
  EXPECT_EQ(b.ran["charged"], 5);
}

TEST(FairScheduler, NewSessionsTogetherGetOneShare) {
  Bench b;
  b.total = 400;
  FairScheduler s(1);
  auto gate = hold(s);
  // Three sessions streaming P-frames of cost 1, and a flood of 100 first frames of cost 5.
  for (int i = 0; i < 3; ++i) b.job(s, s.add_lane(), "running", 1, true, false);
  for (int i = 0; i < 100; ++i) b.job(s, s.add_lane(), "first", 5, false, true);
  gate->set_value();
  b.done.get_future().wait();
  s.shutdown();
  // The start lane is one lane among four: a quarter of the time, 5 units a first frame.
  const int firsts = b.ran["first"];
  const int running = b.ran["running"];
  EXPECT_EQ(firsts + running, 400);
  EXPECT_LE(firsts * 5, running / 3 + 5);
  EXPECT_GE(firsts * 5, running / 3 - 5);
  // Without the start lane the 100 first frames (500 units) would all have run first.
  EXPECT_LT(firsts, 100);
}

// With many busy sessions the start lane weighs a quarter of them: a flood of first frames gets
// a quarter of the time, the running sessions the rest.
TEST(FairScheduler, NewSessionsGetAQuarterAmongMany) {
  Bench b;
  b.total = 800;
  FairScheduler s(1);
  auto gate = hold(s);
  for (int i = 0; i < 12; ++i) b.job(s, s.add_lane(), "running", 1, true, false);
  for (int i = 0; i < 200; ++i) b.job(s, s.add_lane(), "first", 5, false, true);
  gate->set_value();
  b.done.get_future().wait();
  s.shutdown();
  const double first_time = 5.0 * b.ran["first"], running_time = b.ran["running"];
  EXPECT_NEAR(first_time / (first_time + running_time), 0.25, 0.02);
}

// A session's background lane (references rendered in bands) runs on the session's account: a
// session with busy frames and busy background bands gets the time a busy session gets, not
// twice it, and its frames and bands take turns.
TEST(FairScheduler, BackgroundLaneSharesItsSessionsAccount) {
  Bench b;
  b.total = 300;
  FairScheduler s(1);
  auto gate = hold(s);
  auto session = s.add_lane();
  b.job(s, session, "frames", 1, true, false);
  b.job(s, s.add_background_lane(session), "bands", 1, true, false);
  b.job(s, s.add_lane(), "other", 1, true, false);
  gate->set_value();
  b.done.get_future().wait();
  s.shutdown();
  EXPECT_NEAR(b.ran["other"], 150, 2);
  EXPECT_NEAR(b.ran["frames"], 75, 2);
  EXPECT_NEAR(b.ran["bands"], 75, 2);
}

// A background band never starts while its own session's frame is being encoded: on two
// threads, with the session's frame running, the free thread takes another session's job that
// was queued after the band.
TEST(FairScheduler, BackgroundBandYieldsToItsSessionsFrame) {
  FairScheduler s(2);
  auto session = s.add_lane();
  auto band_lane = s.add_background_lane(session);
  std::promise<void> frame_started, release_frame, other_done, band_done;
  std::atomic<bool> band_started{false}, band_seen_by_other{true};
  s.submit(session, false, [&] {
    frame_started.set_value();
    release_frame.get_future().wait();
    return 1.0;
  });
  frame_started.get_future().wait();
  s.submit(band_lane, false, [&] {
    band_started = true;
    band_done.set_value();
    return 1.0;
  });
  s.submit(s.add_lane(), false, [&] {
    band_seen_by_other = band_started.load();
    other_done.set_value();
    return 1.0;
  });
  other_done.get_future().wait();
  EXPECT_FALSE(band_seen_by_other);  // the other session's job ran first
  EXPECT_FALSE(band_started);        // and the band still waits for the frame
  release_frame.set_value();
  band_done.get_future().wait();  // then the band runs
  s.shutdown();
}

// On one thread: a job queued first with the speculative flag `ahead` (a reference rendered
// ahead of the motion), then a busy session that queues its ten jobs one after another; with
// `needed`, the flag clears before the thread is free (the camera came to need the reference).
// The order the eleven jobs ran in.
std::vector<std::string> speculative_then_busy(bool needed) {
  FairScheduler s(1);
  auto gate = hold(s);
  std::vector<std::string> order;  // written by the jobs, on the one thread
  std::promise<void> done;
  const auto ran = [&](const char* name) {
    order.push_back(name);
    if (order.size() == 11) done.set_value();
  };
  auto ahead = std::make_shared<std::atomic<bool>>(true);
  s.submit(
      s.add_lane(), false,
      [&] {
        ran("ahead");
        return 1.0;
      },
      ahead);
  auto busy = s.add_lane();
  int busy_jobs = 0;
  std::function<void()> next = [&] {
    s.submit(busy, false, [&] {
      ran("busy");
      if (++busy_jobs < 10) next();
      return 1.0;
    });
  };
  next();
  if (needed) ahead->store(false);
  gate->set_value();
  done.get_future().wait();
  s.shutdown();
  return order;
}

// A speculative job starts only when no other job can: here after all ten jobs of a busy
// session, queued after it one by one.
TEST(FairScheduler, SpeculativeJobWaitsForEveryOtherJob) {
  const std::vector<std::string> order = speculative_then_busy(false);
  ASSERT_EQ(order.size(), 11u);
  EXPECT_EQ(order.back(), "ahead");
}

// Whether a job is speculative is read when the scheduler picks: one whose flag cleared while
// it waited competes as a needed job, and here, queued first, it runs first.
TEST(FairScheduler, SpeculativeJobThatBecomesNeededRunsInTurn) {
  const std::vector<std::string> order = speculative_then_busy(true);
  ASSERT_EQ(order.size(), 11u);
  EXPECT_EQ(order.front(), "ahead");
}

// others_waiting: another session's queued job counts, the session's own (frames or bands), a
// speculative one and a running one do not.
TEST(FairScheduler, OthersWaitingCountsOtherSessionsQueuedJobs) {
  FairScheduler s(1);
  auto session = s.add_lane();
  auto bands = s.add_background_lane(session);
  auto other = s.add_lane();
  EXPECT_FALSE(s.others_waiting(session));
  auto gate = hold(s);  // the one thread is busy: what is submitted now waits
  s.submit(bands, false, [] { return 1.0; });
  s.submit(session, false, [] { return 1.0; });
  EXPECT_FALSE(s.others_waiting(session));
  s.submit(
      other, false, [] { return 1.0; }, true);
  EXPECT_FALSE(s.others_waiting(session));
  EXPECT_TRUE(s.others_waiting(other));
  s.submit(other, false, [] { return 1.0; });
  EXPECT_TRUE(s.others_waiting(session));
  gate->set_value();
  s.shutdown();
}

TEST(FairScheduler, IdleLaneBanksNoCredit) {
  std::atomic<int> now{0};  // jobs run, advanced by the jobs on the scheduler's one thread
  FairScheduler s(1);
  auto lane_a = s.add_lane(), lane_b = s.add_lane();
  std::vector<char> order;  // written by the jobs only
  std::promise<void> b_queued, done;
  std::function<void(std::shared_ptr<FairScheduler::Lane>, char)> next;
  next = [&](std::shared_ptr<FairScheduler::Lane> lane, char name) {
    s.submit(lane, false, [&, lane, name] {
      if (order.size() >= 40) return 0.0;
      now.store(now.load() + 1);
      order.push_back(name);
      // a's 20th job waits until b has its first job queued: b has been idle for 20 units.
      if (order.size() == 20) b_queued.get_future().wait();
      if (order.size() == 40) done.set_value();
      next(lane, name);
      return 1.0;
    });
  };
  next(lane_a, 'a');
  while (now.load() < 20) std::this_thread::yield();  // a's 20th job holds the thread
  next(lane_b, 'b');
  b_queued.set_value();
  done.get_future().wait();
  s.shutdown();
  // b comes back at the clock, so from then on the two alternate; had it kept its virtual
  // time of 0 it would have run alone for 20 jobs to catch up.
  ASSERT_EQ(order.size(), 40u);
  const std::string tail(order.begin() + 20, order.end());
  EXPECT_EQ(tail, "babababababababababa");
}

TEST(FairScheduler, CancelDropsQueuedJobsAndTheirState) {
  FairScheduler s(1);
  auto gate = hold(s);
  auto lane = s.add_lane();
  auto session = std::make_shared<int>(7);
  std::weak_ptr<int> watch = session;
  std::atomic<bool> ran{false};
  s.submit(lane, true, [session, &ran] {
    ran = true;
    return 0.0;
  });
  s.submit(lane, false, [session, &ran] {
    ran = true;
    return 0.0;
  });
  session.reset();
  EXPECT_EQ(s.cancel(lane), 2);
  EXPECT_TRUE(watch.expired());  // what the jobs held is gone
  EXPECT_EQ(s.cancel(lane), 0);
  gate->set_value();
  s.shutdown();
  EXPECT_FALSE(ran);
}

TEST(FairScheduler, ShutdownDropsQueuedAndFinishesRunning) {
  auto s = std::make_unique<FairScheduler>(1);
  auto gate = hold(*s);
  std::atomic<bool> ran{false};
  auto state = std::make_shared<int>(1);
  std::weak_ptr<int> watch = state;
  s->submit(s->add_lane(), false, [state, &ran] {
    ran = true;
    return 0.0;
  });
  state.reset();
  std::thread stopper([&s] { s.reset(); });  // blocks until the held job ends
  // The queued job is dropped (its state freed) while the held one still runs.
  while (!watch.expired()) std::this_thread::yield();
  gate->set_value();
  stopper.join();
  EXPECT_FALSE(ran);
}

}  // namespace
}  // namespace ibrac::server
