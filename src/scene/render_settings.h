// RenderSettings: the quality knobs of the model renderers, and the presets behind --quality.
//
// The presets set the cost per pixel f(M) (paper Eq. 1); `high` is what scientific rendering
// of publication quality costs, `fast` is for interactive previews. Every knob is exposed on the
// command line so that f(M) can be set to any cost.
#pragma once

#include <string>

namespace ibrac {

enum class Quality { kFast, kHigh };

struct VolumeSettings {
  double step_voxels = 0.5;  // ray-marching step, in voxels of the finest axis
  // A pixel's depth is where accumulated opacity first crosses this level; pixels that never
  // reach it have no depth. docs/paper-notes.md suggests 0.5; 0.05 gives the image-based renderer a
  // depth for translucent tissue too, which on brainsmall.den costs 3.5x fewer bits for the same
  // camera path (docs/results.md, "Depth level").
  double depth_opacity = 0.05;
  double termination_opacity = 0.99;  // early ray termination
  bool shading = true;                // gradient (central differences) Blinn-Phong shading
  bool empty_space_skipping = true;
  std::string transfer_function = "auto";  // preset name or path of a .tf file
};

struct MeshSettings {
  bool shadows = true;      // shadow rays towards each point light
  int max_bounces = 1;      // mirror reflection depth (0: off)
  int ao_samples = 0;       // ambient-occlusion rays per pixel (0: off)
  double ao_radius = 0.15;  // relative to the scene's bounding radius
};

struct RenderSettings {
  Quality quality = Quality::kHigh;
  VolumeSettings volume;
  MeshSettings mesh;
};

// The preset values; individual options are applied on top.
RenderSettings settings_for_quality(Quality q);

}  // namespace ibrac
