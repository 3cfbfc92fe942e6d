#include "server/background_references.h"

#include <algorithm>
#include <cstdio>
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
  task->band_queued = std::chrono::steady_clock::now();
  // The flag itself, not its value now: a reference ahead that becomes due while its band
  // waits is needed from then on (fair_scheduler.h).
  std::shared_ptr<const std::atomic<bool>> speculative(task, &task->ahead);
  scheduler_.submit(
      lane, false, [this, lane, task = std::move(task)] { return band(lane, task); },
      std::move(speculative));
}

void BackgroundReferences::finish(Task& task) {
  task.finished = std::chrono::steady_clock::now();
  task.done.store(true, std::memory_order_release);
  --in_flight_;
}

void BackgroundReferences::log_band(const std::shared_ptr<FairScheduler::Lane>& lane, const Task& t,
                                    int y0, int y1) {
  using Ms = std::chrono::duration<double, std::milli>;
  const auto now = std::chrono::steady_clock::now();
  char line[200];
  std::snprintf(line, sizeof line,
                "session %llu background: band rows %d-%d %s frame %u waited %.0f ms vtime %.0f "
                "clock %.0f",
                static_cast<unsigned long long>(t.session), y0, y1, t.ahead ? "ahead" : "due",
                t.frame_number, Ms(now - t.band_queued).count(), scheduler_.virtual_time(lane),
                scheduler_.clock());
  log_(line);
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
  if (log_) log_band(lane, t, y0, y1);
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
