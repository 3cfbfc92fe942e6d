// BackgroundReferences: the full renders of new IBRAC references, off the sessions' critical path
// (issue 10: "the server never stalls"). When the reference policy wants a new reference, the
// session goes on sending P-frames from the reference the client has, and this renders the new
// one beside them; the session's next frame after the render makes it the base
// (docs/architecture.md, "References in the background").
//
// A reference is rendered in bands of rows, each band one job of the FairScheduler on the
// session's background lane (fair_scheduler.h): charged to the session as its frames are, so
// that sessions share the cores fairly whatever mix of frames and references they ask for; a
// band never starts while the session's own frame is being encoded, and a reference rendered
// ahead of the motion (speculative) only when nothing else waits. Until session 9 the renders
// queued on one low-priority thread of their own: with eight busy sessions on two cores a
// reference came 6 to 20 s after it was asked for, and the P-frames from the old one meanwhile
// left twice the pixels to R_M (docs/results.md, "Fair background references and R_M").
//
// Each session has at most one render in flight; a newer stream or a closed session cancels it
// (the render stops at its next band).
//
// Thread-safe. A Task is shared by the session (which polls and takes it) and its band jobs,
// which run one at a time.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"
#include "render/model_renderer.h"
#include "render/shared_arena.h"
#include "server/fair_scheduler.h"
#include "server/protocol.h"

namespace ibrac::server {

class BackgroundReferences {
 public:
  // A reference is rendered in this many bands of rows (fewer when the image has fewer rows):
  // at 512x512 a band of builtin:volume is about 50 ms of the two cores, the longest a P-frame
  // that arrives during one shares the cores with it.
  static constexpr int kBands = 16;

  struct Task {
    std::shared_ptr<const ModelRenderer> renderer;
    Camera camera;
    OrbitView view;             // the view `camera` was made from, for the frame message
    uint32_t frame_number = 0;  // the displayed frame that has `camera`: the reference's name
    WalkParams stream;
    // Rendered ahead of the motion (references_ahead.h), not for a due frame: speculative. The
    // session clears it when the policy comes to want the reference; from then on its bands,
    // the one queued already too, are needed ones (the scheduler reads this at every pick).
    std::atomic<bool> ahead{false};
    std::atomic<bool> cancel{false};
    std::atomic<bool> done{false};       // set once `reference` is final (or the render gave up)
    std::optional<Reference> reference;  // written by the last band before `done`
    // For the log (serve --verbose): when the task was queued, and when its first band began
    // and its last ended (written before `done`; unset when it never ran).
    std::chrono::steady_clock::time_point submitted{}, started{}, finished{};
    uint64_t session = 0;                                 // the session's id, for the log
    std::chrono::steady_clock::time_point band_queued{};  // when the next band was queued
    // The render so far; only the band jobs, one at a time, touch these.
    ColorImage color;
    DepthImage depth;
    std::vector<uint8_t> view_dependent;
    int next_row = 0;
  };

  // The bands run on `scheduler`'s threads, their R_M on `arena`; both must outlive the jobs
  // (the server shuts the scheduler down first).
  // With `log`, a line per band (serve --verbose): when it started, after how long in the
  // queue, and the session's virtual time against the scheduler's clock.
  BackgroundReferences(FairScheduler& scheduler, SharedArena& arena,
                       std::function<void(const std::string&)> log = {})
      : scheduler_(scheduler), arena_(arena), log_(std::move(log)) {}
  BackgroundReferences(const BackgroundReferences&) = delete;
  BackgroundReferences& operator=(const BackgroundReferences&) = delete;

  // Queues the render of `task` on `lane` (a background lane of the session); the caller keeps
  // the task and polls task->done.
  void submit(const std::shared_ptr<FairScheduler::Lane>& lane, std::shared_ptr<Task> task);

  // Renders not yet done, of every session (for the log).
  int in_flight() const { return in_flight_.load(); }

 private:
  void queue_band(const std::shared_ptr<FairScheduler::Lane>& lane, std::shared_ptr<Task> task);
  // One band of `task`; returns its charge (render_charge.h).
  double band(const std::shared_ptr<FairScheduler::Lane>& lane, const std::shared_ptr<Task>& task);
  void finish(Task& task);
  void log_band(const std::shared_ptr<FairScheduler::Lane>& lane, const Task& task, int y0, int y1);

  FairScheduler& scheduler_;
  SharedArena& arena_;
  std::function<void(const std::string&)> log_;
  std::atomic<int> in_flight_{0};
};

}  // namespace ibrac::server
