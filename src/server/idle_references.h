// IdleReferences: references ahead of a drag rendered on the cores' idle time
// (`serve --background-references idle`, what `auto` gives on 2 cores; issue 10: "no frame of a
// drag waits for a full render").
//
// On 2 cores a reference rendered beside the P-frames at normal priority takes the core the next
// P-frame needs (docs/results.md, session 10: P-frames' p99 106-132 ms against 47-72), so there
// the frame that needs a new reference waits for its full render (web_server.cpp,
// frame_in_foreground). Yet a one-client drag leaves the cores about a third idle: the server
// waits for the page's next camera, the page for the server's frame. Here the next reference
// ahead of the drag is rendered in that idle time, one row at a time, on threads of the
// lowest scheduling class the OS has (Linux SCHED_IDLE: they run only when no other thread of
// the machine wants the core, and a waking thread takes it from them at once), never on the
// shared TBB arena (whose threads run the P-frames). When the frame that needs the reference
// comes, take() finishes the rows the idle threads have not (on the arena, as any full render);
// on a busy machine that is all of them, as before, and on a quiet one none.
//
// Each session has at most one task; a newer camera path or stream cancels it. Rows go to the
// idle threads in order, oldest task first, so the task a session will need first is the one
// that progresses. A row is rendered by render_row() (the same pixels as render_frame's), so the
// reference is the full render of its camera, whichever threads rendered which rows.
//
// Thread-safe: submit(), cancel() and take() may be called from any thread, and never wait for
// an idle thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"
#include "render/model_renderer.h"
#include "render/shared_arena.h"
#include "server/protocol.h"

namespace ibrac::server {

class IdleReferences {
 public:
  struct Task {
    // Sizes the images for `camera`. The renderer must be the stream's (kept alive here).
    // Made by new_task(), not directly.
    Task(std::shared_ptr<const ModelRenderer> renderer, const Camera& camera, const OrbitView& view,
         const WalkParams& stream);

    const std::shared_ptr<const ModelRenderer> renderer;
    const Camera camera;
    const OrbitView view;  // the view `camera` was made from, for the frame message
    const WalkParams stream;
    std::chrono::steady_clock::time_point submitted{};
    // Called by the idle thread that finishes the last row (serve --verbose logs it, the tests
    // wait for that line: the one lock an idle thread takes, stderr's, and only with -v). Set
    // before submit(); it must not need the session, which may be gone.
    std::function<void()> on_done;

    // Rows the idle threads have finished, for the log and the tests.
    int rows_done() const { return rows_done_.load(std::memory_order_relaxed); }
    int rows() const { return camera.height; }

   private:
    friend class IdleReferences;
    // The next row an idle thread may start; rows() or more once cancelled or taken.
    std::atomic<int> next_row_{0};
    std::atomic<int> rows_done_{0};
    // Per row: set (release) once an idle thread has written all of it.
    std::unique_ptr<std::atomic<uint8_t>[]> row_done_;
    ColorImage color_;
    DepthImage depth_;
    std::vector<uint8_t> view_dependent_;
    Task* retired_next_ = nullptr;  // see new_task()
  };

  // A task for submit(). Its last owner may be an idle thread (the queue, or the row it is on);
  // such a thread never frees it: its buffers are megabytes, whose free would take an allocator
  // lock that a frame's threads may need, on a thread that may then not run again for seconds.
  // It is set aside instead, and freed by the next submit() or take(), or ~IdleReferences.
  static std::shared_ptr<Task> new_task(std::shared_ptr<const ModelRenderer> renderer,
                                        const Camera& camera, const OrbitView& view,
                                        const WalkParams& stream);

  // What take() gives: the reference, and the rows the caller rendered (their fraction of the
  // reference's, and the time take() took).
  struct Taken {
    Reference reference;
    OrbitView view;  // the task's
    int foreground_rows = 0;
    double foreground_fraction = 0;
    double render_ms = 0;
  };

  // `threads` idle threads; 0: none (the tests' machine without idle time: take() renders all).
  explicit IdleReferences(int threads);
  // Stops the threads (a row in progress finishes first).
  ~IdleReferences();
  IdleReferences(const IdleReferences&) = delete;
  IdleReferences& operator=(const IdleReferences&) = delete;

  // Queues `task`'s rows for the idle threads, first building what its renderer would build
  // lazily under a lock (ModelRenderer::build_lazy_state: no idle thread may hold one).
  void submit(std::shared_ptr<Task> task);
  // No more rows of `task` start (the session dropped it).
  static void cancel(Task& task);
  // Ends `task`: the rows the idle threads finished, and the others rendered now by the caller
  // on `arena`, made into the reference numbered `frame_number`. Rows an idle thread is still
  // rendering are rendered again, not waited for: on a busy machine it may not run for long.
  static Taken take(Task& task, SharedArena& arena, uint32_t frame_number);

  // While one lives, no idle row starts (a row in progress ends): the server marks each frame's
  // encode so, so that idle rows never share the cores with it. SCHED_IDLE alone leaves the
  // idle rows the cores a frame's serial parts do not use, and beside them the frame was slower
  // (the caches and memory the two share; docs/results.md, "References on the idle cores").
  class Busy {
   public:
    explicit Busy(IdleReferences* idle) : idle_(idle) {
      if (idle_) idle_->busy_.fetch_add(1);
    }
    ~Busy() {
      if (idle_ && idle_->busy_.fetch_sub(1) == 1) idle_->busy_.notify_all();
    }
    Busy(const Busy&) = delete;
    Busy& operator=(const Busy&) = delete;

   private:
    IdleReferences* idle_;
  };

  // Whether the threads run at the OS's idle priority (false where it could not be set: they
  // then run at the lowest nice level).
  bool idle_priority() const { return idle_priority_.load(); }

 private:
  // Tasks submitted and not yet seen by an idle thread: a lock-free stack, so that a session
  // never waits for a lock an idle thread holds (one descheduled on a busy machine may not run
  // again for seconds).
  struct Incoming {
    std::shared_ptr<Task> task;
    Incoming* next = nullptr;
  };

  void run();
  // Moves the incoming tasks, oldest first, to the back of queue_ (mu_ held).
  void drain_incoming();
  // new_task()'s deleter, and the freeing of what idle threads set aside.
  static void release(Task* task);
  static void free_set_aside();

  std::atomic<Incoming*> incoming_{nullptr};
  std::atomic<uint32_t> submissions_{0};  // bumped after each submit; the idle threads wait on it
  std::atomic<bool> stop_{false};
  std::atomic<int> busy_{0};  // Busy guards alive (and 1 once stopping)
  // Only the idle threads take mu_ (a session never does: see Incoming).
  std::mutex mu_;
  std::deque<std::shared_ptr<Task>> queue_;  // tasks with rows left to start, oldest first
  std::atomic<bool> idle_priority_{true};
  std::vector<std::thread> threads_;
};

}  // namespace ibrac::server
