// What every volume loader promises for a file that loads (volume/volume_io.h): a grid whose
// value count matches its dimensions, values in [0, 1], a positive finite spacing, and an
// orientation that is a permutation of the axes.
#pragma once

#include <cmath>

#include "fuzz_support.h"
#include "volume/volume_io.h"

namespace ibrac::fuzz {

inline void expect_valid_volume(const VolumeData& v) {
  const VolumeGrid& g = v.grid;
  for (int i = 0; i < 3; ++i) IBRAC_FUZZ_EXPECT(g.dims[i] >= 1, "dimension %d is %d", i, g.dims[i]);
  const size_t n = static_cast<size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  IBRAC_FUZZ_EXPECT(g.values.size() == n, "%zu values for %zu voxels", g.values.size(), n);
  for (float f : g.values) IBRAC_FUZZ_EXPECT(f >= 0.0f && f <= 1.0f, "value %g outside [0, 1]", f);
  for (int i = 0; i < 3; ++i) {
    const double s = g.spacing[i];
    IBRAC_FUZZ_EXPECT(std::isfinite(s) && s > 0, "spacing %d is %g", i, s);
  }
  bool used[3] = {false, false, false};
  for (int w = 0; w < 3; ++w) {
    const int a = v.orientation.axis[w];
    IBRAC_FUZZ_EXPECT(a >= 0 && a < 3 && !used[a], "orientation is not a permutation");
    used[a] = true;
  }
}

}  // namespace ibrac::fuzz

#include "render/model_renderer.h"
#include "scene/camera_path.h"
#include "scene/scene.h"

namespace ibrac::fuzz {

// Loads `path` through load_volume_file (the CLI's dispatch) and checks the result; with
// `render`, also builds the whole scene (transfer function chosen from the data, renderer) with
// load_scene and renders an 8 x 6 frame from the default camera, which must be finite.
inline void check_volume_file(const std::string& path, const RawVolumeOptions& raw, bool render) {
  StatusOr<VolumeData> v = load_volume_file(path, raw);
  expect_names_file(v.status(), path);
  if (!v.ok()) return;
  expect_valid_volume(*v);
  if (!render) return;
  SceneOptions options;
  options.render = settings_for_quality(Quality::kFast);
  options.raw = raw;
  StatusOr<Scene> scene = load_scene(path, options);
  expect_names_file(scene.status(), path);
  if (!scene.ok()) return;
  const ModelRenderer& r = *scene->renderer;
  const Camera cam = default_camera(r.bounds(), 8, 6);
  ColorImage color;
  DepthImage depth;
  render_frame(r, cam, &color, &depth);
  for (float d : depth.pixels) IBRAC_FUZZ_EXPECT(!(d < 0) && !std::isnan(d), "depth %g", d);
}

}  // namespace ibrac::fuzz
