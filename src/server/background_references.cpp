#include "server/background_references.h"

#include <algorithm>
#include <exception>

#include "encoder/encoder.h"
#include "server/render_charge.h"

namespace ibrac::server {

void BackgroundReferences::submit(const std::shared_ptr<FairScheduler::Lane>& lane,
                                  std::shared_ptr<Task> task) {
  task->submitted = std::chrono::steady_clock::now();
  ++in_flight_;
  queue_band(lane, std::move(task));
}

void BackgroundReferences::queue_band(const std::shared_ptr<FairScheduler::Lane>& lane,
                                      std::shared_ptr<Task> task) {
  const bool speculative = task->ahead.load();
  scheduler_.submit(
      lane, false, [this, lane, task = std::move(task)] { return band(lane, task); }, speculative);
}

void BackgroundReferences::finish(Task& task) {
  task.finished = std::chrono::steady_clock::now();
  task.done.store(true, std::memory_order_release);
  --in_flight_;
}

double BackgroundReferences::band(const std::shared_ptr<FairScheduler::Lane>& lane,
                                  const std::shared_ptr<Task>& task) {
  Task& t = *task;
  if (t.cancel.load()) {
    finish(t);
    return 0;
  }
  const int w = t.camera.width, h = t.camera.height;
  if (t.next_row == 0) {
    t.started = std::chrono::steady_clock::now();
    t.color = ColorImage(w, h);
    t.depth = DepthImage(w, h, kBackgroundDepth);
    t.view_dependent.assign(static_cast<size_t>(w) * h, 0);
  }
  const int rows = std::max(1, (h + kBands - 1) / kBands);
  const int y0 = t.next_row, y1 = std::min(h, y0 + rows);
  bool rendered = false;
  try {
    arena_.execute([&] {
      rendered = render_rows(*t.renderer, t.camera, y0, y1, &t.color, &t.depth, &t.view_dependent,
                             &t.cancel);
    });
    if (rendered && y1 == h)
      t.reference = reference_from_render(t.camera, std::move(t.color), t.depth,
                                          std::move(t.view_dependent), t.stream, t.frame_number);
  } catch (const std::exception&) {
    rendered = false;  // out of memory: the session goes on without this reference
  }
  const double charge = reference_charge(w, y1 - y0);
  t.next_row = y1;
  if (rendered && y1 < h) {
    queue_band(lane, task);
  } else {
    finish(t);
  }
  return charge;
}

}  // namespace ibrac::server
