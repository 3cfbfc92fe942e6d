// MeshSettings: the quality knobs of the mesh ray tracer (mesh/mesh_scene.h). The scene layer
// above (scene/render_settings.h) fills them from quality presets and command-line options.
#pragma once

namespace ibrac {

struct MeshSettings {
  bool shadows = true;      // shadow rays towards each point light
  int max_bounces = 1;      // mirror reflection depth (0: off)
  int ao_samples = 0;       // ambient-occlusion rays per pixel (0: off)
  double ao_radius = 0.15;  // relative to the scene's bounding radius
};

}  // namespace ibrac
