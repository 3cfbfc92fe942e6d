// What every codec benchmark starts from: a scene loaded at a quality preset and the cameras of
// a path through it, or one line saying why not.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "base/status.h"
#include "scene/camera_path.h"
#include "scene/scene.h"

namespace ibrac {

struct BenchScene {
  std::shared_ptr<const ModelRenderer> renderer;
  std::vector<Camera> cameras;
};

// `options.render` is replaced by the preset named by `quality` ("fast" or anything else for
// high) before `tweak` may adjust it.
template <typename Tweak>
StatusOr<BenchScene> load_bench_scene(const std::string& spec, const std::string& quality,
                                      const PathSpec& path, int width, int height, Tweak tweak) {
  SceneOptions options;
  options.render = settings_for_quality(quality == "fast" ? Quality::kFast : Quality::kHigh);
  tweak(&options.render);
  IBRAC_ASSIGN_OR_RETURN(Scene scene, load_scene(spec, options));
  IBRAC_ASSIGN_OR_RETURN(std::vector<Camera> cameras,
                         make_camera_path(path, scene.renderer->bounds(), width, height));
  return BenchScene{scene.renderer, std::move(cameras)};
}

}  // namespace ibrac
