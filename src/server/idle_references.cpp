#include "server/idle_references.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <utility>

#include "encoder/encoder.h"

#if defined(__linux__)
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace ibrac::server {

namespace {

// Set on the idle threads: tasks they drop last are set aside (IdleReferences::new_task).
thread_local bool t_idle_thread = false;
// Tasks set aside by idle threads, of every IdleReferences; a lock-free stack.
std::atomic<IdleReferences::Task*> g_set_aside{nullptr};

// The calling thread runs only when nothing else wants the core: Linux's SCHED_IDLE (a waking
// thread of any other class preempts it at once), else nice 19. False when only nice was set.
bool lower_this_threads_priority() {
#if defined(__linux__)
  sched_param param{};
  param.sched_priority = 0;
  if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &param) == 0) return true;
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
#endif
  return false;
}

// Row y of `from` into `to` (same size).
template <typename T>
void copy_row(const std::vector<T>& from, size_t width, int y, std::vector<T>* to) {
  const auto first = from.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(y) * width);
  std::copy(first, first + static_cast<std::ptrdiff_t>(width),
            to->begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(y) * width));
}

}  // namespace

IdleReferences::Task::Task(std::shared_ptr<const ModelRenderer> r, const Camera& c,
                           const OrbitView& v, const WalkParams& s)
    : renderer(std::move(r)),
      camera(c),
      view(v),
      stream(s),
      row_done_(new std::atomic<uint8_t>[static_cast<size_t>(c.height)]),
      color_(c.width, c.height),
      depth_(c.width, c.height, kBackgroundDepth),
      view_dependent_(static_cast<size_t>(c.width) * c.height, 0) {
  for (int y = 0; y < c.height; ++y) row_done_[static_cast<size_t>(y)].store(0);
}

std::shared_ptr<IdleReferences::Task> IdleReferences::new_task(
    std::shared_ptr<const ModelRenderer> renderer, const Camera& camera, const OrbitView& view,
    const WalkParams& stream) {
  return std::shared_ptr<Task>(new Task(std::move(renderer), camera, view, stream), &release);
}

void IdleReferences::release(Task* task) {
  if (!t_idle_thread) {
    delete task;
    return;
  }
  task->retired_next_ = g_set_aside.load(std::memory_order_relaxed);
  while (!g_set_aside.compare_exchange_weak(task->retired_next_, task, std::memory_order_release,
                                            std::memory_order_relaxed)) {
  }
}

void IdleReferences::free_set_aside() {
  for (Task* t = g_set_aside.exchange(nullptr, std::memory_order_acquire); t;)
    delete std::exchange(t, t->retired_next_);
}

IdleReferences::IdleReferences(int threads) {
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { run(); });
}

IdleReferences::~IdleReferences() {
  stop_.store(true);
  busy_.fetch_add(1);
  busy_.notify_all();
  submissions_.fetch_add(1);
  submissions_.notify_all();
  for (std::thread& t : threads_) t.join();
  for (Incoming* n = incoming_.exchange(nullptr); n;) delete std::exchange(n, n->next);
  queue_.clear();
  free_set_aside();
}

void IdleReferences::submit(std::shared_ptr<Task> task) {
  free_set_aside();
  task->renderer->build_lazy_state();
  task->submitted = std::chrono::steady_clock::now();
  auto* node = new Incoming{std::move(task), incoming_.load(std::memory_order_relaxed)};
  while (!incoming_.compare_exchange_weak(node->next, node, std::memory_order_release,
                                          std::memory_order_relaxed)) {
  }
  submissions_.fetch_add(1, std::memory_order_release);
  submissions_.notify_all();
}

void IdleReferences::cancel(Task& task) {
  task.next_row_.store(task.rows());
}

void IdleReferences::drain_incoming() {
  Incoming* n = incoming_.exchange(nullptr, std::memory_order_acquire);
  std::vector<std::shared_ptr<Task>> newest_first;
  while (n) {
    newest_first.push_back(std::move(n->task));
    delete std::exchange(n, n->next);
  }
  for (auto t = newest_first.rbegin(); t != newest_first.rend(); ++t) queue_.push_back(*t);
}

void IdleReferences::run() {
  t_idle_thread = true;
  if (!lower_this_threads_priority()) idle_priority_ = false;
  for (;;) {
    // Read before looking for work: a submit after the look changes it, so the wait below
    // returns at once instead of missing it.
    const uint32_t seen = submissions_.load(std::memory_order_acquire);
    for (int busy = busy_.load(); busy > 0 && !stop_.load(); busy = busy_.load()) busy_.wait(busy);
    if (stop_.load()) return;
    std::shared_ptr<Task> task;
    int y = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      drain_incoming();
      while (!queue_.empty()) {
        y = queue_.front()->next_row_.fetch_add(1);
        if (y < queue_.front()->rows()) {
          task = queue_.front();
          break;
        }
        queue_.pop_front();  // every row started (or the task was cancelled or taken)
      }
    }
    if (!task) {
      submissions_.wait(seen, std::memory_order_acquire);
      continue;
    }
    render_row(*task->renderer, task->camera, y, &task->color_, &task->depth_,
               &task->view_dependent_);
    task->row_done_[static_cast<size_t>(y)].store(1, std::memory_order_release);
    if (task->rows_done_.fetch_add(1, std::memory_order_relaxed) + 1 == task->rows() &&
        task->on_done)
      task->on_done();
  }
}

IdleReferences::Taken IdleReferences::take(Task& task, SharedArena& arena, uint32_t frame_number) {
  free_set_aside();
  const auto start = std::chrono::steady_clock::now();
  const int w = task.camera.width, h = task.rows();
  // From here on no idle thread starts a row; one may still be writing the row it has.
  const int started = std::min(h, task.next_row_.exchange(h));
  std::vector<int> left;
  for (int y = 0; y < h; ++y)
    if (!(y < started && task.row_done_[static_cast<size_t>(y)].load(std::memory_order_acquire)))
      left.push_back(y);
  ColorImage color;
  DepthImage depth;
  std::vector<uint8_t> view_dependent;
  if (left.empty()) {
    // Every row written (and seen so, above): no idle thread writes the images again.
    color = std::move(task.color_);
    depth = std::move(task.depth_);
    view_dependent = std::move(task.view_dependent_);
  } else {
    // Rows an idle thread may still be writing are rendered anew, into images of our own.
    color = ColorImage(w, h);
    depth = DepthImage(w, h, kBackgroundDepth);
    view_dependent.assign(static_cast<size_t>(w) * h, 0);
    const size_t width = static_cast<size_t>(w);
    for (int y = 0, k = 0; y < h; ++y) {
      if (k < static_cast<int>(left.size()) && left[static_cast<size_t>(k)] == y) {
        ++k;
        continue;
      }
      copy_row(task.color_.pixels, width, y, &color.pixels);
      copy_row(task.depth_.pixels, width, y, &depth.pixels);
      copy_row(task.view_dependent_, width, y, &view_dependent);
    }
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, left.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i)
              render_row(*task.renderer, task.camera, left[i], &color, &depth, &view_dependent);
          });
    });
  }
  Taken out;
  out.view = task.view;
  out.foreground_rows = static_cast<int>(left.size());
  out.foreground_fraction = static_cast<double>(left.size()) / h;
  out.reference = reference_from_render(task.camera, std::move(color), depth,
                                        std::move(view_dependent), task.stream, frame_number);
  out.render_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace ibrac::server
