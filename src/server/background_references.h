// BackgroundReferences: the full renders of new IBRAC references, off the sessions' critical path
// (issue 10: "the server never stalls"). When the reference policy wants a new reference, the
// session goes on sending P-frames from the reference the client has, and this renders the new
// one beside them; the session's next frame after the render makes it the base
// (docs/architecture.md, "References in the background").
//
// The renders run on their own threads, at a lower OS priority (nice +5) and in a TBB arena of
// low priority, so that a P-frame a client waits for gets the cores first and a reference uses
// what is spare. Each session has at most one render in flight; a newer stream or a closed
// session cancels it (the render stops at its next row band).
//
// Thread-safe. A Task is shared by the session (which polls and takes it) and the render thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "base/camera.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"
#include "render/model_renderer.h"
#include "server/protocol.h"

namespace ibrac::server {

class BackgroundReferences {
 public:
  struct Task {
    std::shared_ptr<const ModelRenderer> renderer;
    Camera camera;
    OrbitView view;             // the view `camera` was made from, for the frame message
    uint32_t frame_number = 0;  // the displayed frame that has `camera`: the reference's name
    WalkParams stream;
    bool ahead = false;  // rendered ahead of the motion (references_ahead.h), not for a due frame
    std::atomic<bool> cancel{false};
    std::atomic<bool> done{false};       // set once `reference` is final (or the render gave up)
    std::optional<Reference> reference;  // written by the render thread before `done`
  };

  // threads >= 1; concurrency: the low-priority arena's (0: all cores).
  BackgroundReferences(int threads, int concurrency);
  // Cancels what is queued or running and joins the threads.
  ~BackgroundReferences();
  BackgroundReferences(const BackgroundReferences&) = delete;
  BackgroundReferences& operator=(const BackgroundReferences&) = delete;

  // Queues the render of `task`; the caller keeps the task and polls task->done.
  void submit(std::shared_ptr<Task> task);

 private:
  void work();

  int concurrency_;
  std::mutex mu_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::deque<std::shared_ptr<Task>> queue_;
  std::vector<std::thread> threads_;
};

}  // namespace ibrac::server
