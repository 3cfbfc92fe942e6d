#include "scene/render_settings.h"

namespace ibrac {

RenderSettings settings_for_quality(Quality q) {
  RenderSettings s;
  s.quality = q;
  switch (q) {
    case Quality::kFast:
      // An interactive preview: one sample per voxel, direct light and hard shadows only.
      s.volume.step_voxels = 1.0;
      s.volume.shading = true;
      s.mesh.ao_samples = 0;
      s.mesh.max_bounces = 0;
      s.mesh.shadows = true;
      break;
    case Quality::kHigh:
      // Publication quality, the cost f(M) the paper's acceleration claim is about: two
      // samples per voxel, 16 ambient-occlusion rays and one mirror bounce per pixel.
      s.volume.step_voxels = 0.5;
      s.volume.shading = true;
      s.mesh.ao_samples = 16;
      s.mesh.max_bounces = 1;
      s.mesh.shadows = true;
      break;
  }
  return s;
}

}  // namespace ibrac
