// RenderSettings: the quality knobs of both model renderers together (each layer defines its
// own: volume/volume_options.h, mesh/mesh_settings.h), and the presets behind --quality.
//
// The presets set the cost per pixel f(M) (paper Eq. 1); `high` is what scientific rendering
// of publication quality costs, `fast` is for interactive previews. Every knob is exposed on the
// command line so that f(M) can be set to any cost.
#pragma once

#include "mesh/mesh_settings.h"
#include "volume/volume_options.h"

namespace ibrac {

enum class Quality { kFast, kHigh };

struct RenderSettings {
  Quality quality = Quality::kHigh;
  VolumeSettings volume;
  MeshSettings mesh;
};

// The preset values; individual options are applied on top.
RenderSettings settings_for_quality(Quality q);

}  // namespace ibrac
