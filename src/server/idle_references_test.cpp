// IdleReferences (server/idle_references.h): whichever rows the idle threads rendered and
// whichever the caller of take() did, the reference is render_reference()'s of its camera.
#include "server/idle_references.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "encoder/encoder.h"
#include "scene/scene.h"
#include "server/protocol.h"

namespace ibrac::server {
namespace {

struct Fixture {
  std::shared_ptr<const ModelRenderer> renderer;
  Camera camera;
  OrbitView view;
  WalkParams params;
};

Fixture fixture(const std::string& scene_name, int width, int height, double azimuth) {
  SceneOptions so;
  so.render = settings_for_quality(Quality::kFast);
  StatusOr<Scene> scene = load_scene(scene_name, so);
  EXPECT_TRUE(scene.ok()) << scene.status().message();
  Fixture f;
  f.renderer = scene->renderer;
  f.view.azimuth = azimuth;
  f.view.elevation = 20;
  f.view.distance = 2.6 * scene->renderer->bounds().radius();
  f.view.target = scene->renderer->bounds().center();
  StatusOr<Camera> camera = orbit_camera(f.view, width, height);
  EXPECT_TRUE(camera.ok()) << camera.status().message();
  f.camera = *camera;
  f.params.bounds = scene->renderer->bounds();
  f.params.tolerance = 0.05;
  f.params.background = scene->renderer->background();
  f.params.depth_bits = 12;
  return f;
}

void expect_same_reference(const Reference& got, const Reference& want) {
  EXPECT_EQ(got.frame_number, want.frame_number);
  EXPECT_TRUE(got.camera == want.camera);
  EXPECT_TRUE(got.color.pixels == want.color.pixels);
  EXPECT_EQ(got.depth_code, want.depth_code);
  EXPECT_EQ(got.view_dependent, want.view_dependent);
  EXPECT_EQ(got.translucent, want.translucent);
}

// Waits (without a time limit a busy machine could break: the test's own timeout is the bound)
// until the idle threads have rendered `rows` rows of `task`.
void wait_for_rows(const IdleReferences::Task& task, int rows) {
  while (task.rows_done() < rows) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

TEST(IdleReferences, TakenReferenceIsTheFullRenderWhoeverRenderedItsRows) {
  for (const char* scene : {"builtin:volume", "builtin:mesh"}) {
    SCOPED_TRACE(scene);
    const Fixture f = fixture(scene, 96, 64, 30);
    const Reference want = render_reference(*f.renderer, f.camera, f.params, 7);
    SharedArena arena(2);
    IdleReferences idle(2);

    // The idle threads rendered every row: take() renders none.
    auto all = IdleReferences::new_task(f.renderer, f.camera, f.view, f.params);
    idle.submit(all);
    wait_for_rows(*all, all->rows());
    IdleReferences::Taken taken = IdleReferences::take(*all, arena, 7);
    EXPECT_EQ(taken.foreground_rows, 0);
    EXPECT_EQ(taken.foreground_fraction, 0);
    expect_same_reference(taken.reference, want);
  }
}

TEST(IdleReferences, TakenMidwayTheCallerRendersTheRowsLeft) {
  // Large enough that the idle threads are still at it when take() comes.
  const Fixture f = fixture("builtin:volume", 512, 384, 30);
  const Reference want = render_reference(*f.renderer, f.camera, f.params, 7);
  SharedArena arena(2);
  IdleReferences idle(2);
  auto some = IdleReferences::new_task(f.renderer, f.camera, f.view, f.params);
  idle.submit(some);
  wait_for_rows(*some, 1);
  const IdleReferences::Taken taken = IdleReferences::take(*some, arena, 7);
  EXPECT_GT(taken.foreground_rows, 0);
  EXPECT_LT(taken.foreground_rows, some->rows());
  EXPECT_EQ(taken.foreground_fraction, static_cast<double>(taken.foreground_rows) / some->rows());
  expect_same_reference(taken.reference, want);
}

// While a frame is encoded (an IdleReferences::Busy lives) no row starts; after it, they do.
TEST(IdleReferences, NoRowStartsWhileAFrameEncodes) {
  const Fixture f = fixture("builtin:mesh", 64, 48, 0);
  IdleReferences idle(2);
  auto task = IdleReferences::new_task(f.renderer, f.camera, f.view, f.params);
  {
    const IdleReferences::Busy frame(&idle);
    const IdleReferences::Busy another(&idle);
    idle.submit(task);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_EQ(task->rows_done(), 0);
  }
  wait_for_rows(*task, task->rows());
}

TEST(IdleReferences, WithoutIdleThreadsOrCancelledTakeRendersTheRest) {
  const Fixture f = fixture("builtin:volume", 64, 48, -40);
  const Reference want = render_reference(*f.renderer, f.camera, f.params, 3);
  SharedArena arena(2);
  {
    IdleReferences idle(0);  // no idle time at all: the caller renders every row
    auto task = IdleReferences::new_task(f.renderer, f.camera, f.view, f.params);
    idle.submit(task);
    IdleReferences::Taken taken = IdleReferences::take(*task, arena, 3);
    EXPECT_EQ(taken.foreground_rows, task->rows());
    EXPECT_EQ(taken.foreground_fraction, 1);
    EXPECT_EQ(task->rows_done(), 0);
    expect_same_reference(taken.reference, want);
  }
  // A cancelled task gets no more rows; taking it anyway still gives the whole reference.
  IdleReferences idle(2);
  auto task = IdleReferences::new_task(f.renderer, f.camera, f.view, f.params);
  IdleReferences::cancel(*task);
  idle.submit(task);
  auto other = IdleReferences::new_task(f.renderer, f.camera, f.view, f.params);
  idle.submit(other);
  wait_for_rows(*other, other->rows());  // the queue went past the cancelled one
  EXPECT_EQ(task->rows_done(), 0);
  expect_same_reference(IdleReferences::take(*task, arena, 3).reference, want);
}

// The destructor ends the threads after the rows in progress, however many are left.
TEST(IdleReferences, StopsWithTasksLeft) {
  const Fixture f = fixture("builtin:volume", 512, 384, 10);
  auto idle = std::make_unique<IdleReferences>(1);
  std::vector<std::shared_ptr<IdleReferences::Task>> tasks;
  for (int i = 0; i < 4; ++i) {
    tasks.push_back(IdleReferences::new_task(f.renderer, f.camera, f.view, f.params));
    idle->submit(tasks.back());
  }
  idle.reset();
  int done = 0, rows = 0;
  for (const auto& t : tasks) done += t->rows_done(), rows += t->rows();
  EXPECT_LT(done, rows);
}

}  // namespace
}  // namespace ibrac::server
