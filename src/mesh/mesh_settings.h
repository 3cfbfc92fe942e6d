// MeshSettings: the quality knobs of the mesh ray tracer (mesh/mesh_scene.h). The scene layer
// above (scene/render_settings.h) fills them from quality presets and command-line options.
#pragma once

#include "base/up_axis.h"
#include "render/clip.h"

namespace ibrac {

inline constexpr int kMaxSamplesPerPixel = 64;
// Off by default, chosen on the dragon (docs/results.md, "View-dependent pixels"): at 0.05 the
// derived frames gain 0.4 dB for 7 times the P-frame bits.
inline constexpr double kDefaultViewDependentThreshold = 0.0;

struct MeshSettings {
  bool shadows = true;  // shadow rays towards each point light
  int max_bounces = 1;  // mirror reflection depth (0: off)
  int ao_samples = 0;   // ambient-occlusion rays per pixel (0: off)
  // Anti-aliasing: rays per pixel, at fixed places inside it, averaged (1: one through the
  // center). Each ray gets its own ambient-occlusion rays and bounces, so the cost is n times.
  int samples_per_pixel = 1;
  double ao_radius = 0.15;  // relative to the scene's bounding radius
  // View-dependent pixels (RenderSample::view_dependent): a pixel is marked when the part of
  // its linear radiance that depends on the view direction, its specular highlights plus the
  // mirror reflection of another surface (not of the smooth sky), reaches this in some channel
  // and some sample. 0 or less: no pixel is marked.
  double view_dependent_threshold = kDefaultViewDependentThreshold;
  // Mesh files only (the built-in scene is built y-up on its own floor):
  UpAxis up = UpAxis::kPlusY;  // the file's up axis, turned to world +y before placing
  bool floor = true;           // the checkered ground plane under the model
  // One light that turns with the camera (above and left of the eye) instead of the scene's
  // fixed lights.
  bool headlight = false;
  // Cut away part of the model (render/clip.h), never the ground plane; none by default.
  ClipSettings clip;
};

}  // namespace ibrac
