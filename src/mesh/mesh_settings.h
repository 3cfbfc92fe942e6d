// MeshSettings: the quality knobs of the mesh ray tracer (mesh/mesh_scene.h). The scene layer
// above (scene/render_settings.h) fills them from quality presets and command-line options.
#pragma once

#include <cstdint>

#include "base/up_axis.h"
#include "render/clip.h"

namespace ibrac {

inline constexpr int kMaxSamplesPerPixel = 64;
inline constexpr double kMaxSilhouetteMargin = 4.0;  // pixels
// The default tolerance of the image-based renderer (encoder.h, kDefaultTolerance): rays of one
// pixel whose depths differ more see two surfaces.
inline constexpr double kSilhouetteDepthSpread = 0.05;
// Off by default, chosen on the dragon (docs/results.md, "View-dependent pixels"): at 0.05 the
// derived frames gain 0.4 dB for 7 times the P-frame bits.
inline constexpr double kDefaultViewDependentThreshold = 0.0;

// How the rays of an anti-aliased pixel (samples_per_pixel > 1) spread: over the pixel (box),
// or over its 2x2 neighbourhood with a tent's density (the box filtered by itself). The tent
// image is a little softer and resamples better: an edge warped by the image-based renderer's
// bilinear interpolation errs by about 2.5 times less in squared error (docs/results.md,
// "builtin:mesh's zoom at 36 dB").
enum class PixelFilter : uint8_t { kBox, kTent };

struct MeshSettings {
  bool shadows = true;  // shadow rays towards each point light
  int max_bounces = 1;  // mirror reflection depth (0: off)
  int ao_samples = 0;   // ambient-occlusion rays per pixel (0: off)
  // Anti-aliasing: rays per pixel, at fixed places inside it, averaged (1: one through the
  // center). Each ray gets its own ambient-occlusion rays and bounces, so the cost is n times.
  int samples_per_pixel = 1;
  PixelFilter pixel_filter = PixelFilter::kBox;
  // A pixel that shows nothing (no ray met a surface) but lies within this many pixels of a
  // surface (eight rays at that distance, across, down and diagonally) keeps the background
  // color with that surface's depth: a reference's outlines widened, so that the image-based
  // renderer does not prove a miss for a pixel just outside a silhouette that anti-aliasing
  // partly covers (docs/results.md). 0: off, the depth of such a pixel stays the background's.
  double silhouette_margin = 0;
  // Marks outlines as view-dependent (RenderSample::view_dependent), so that derived frames
  // render them instead of warping them: the pixels whose rays disagree (some meet nothing, or
  // their depths differ by more than kSilhouetteDepthSpread of the nearest) and those that
  // silhouette_margin gave a depth. An anti-aliased outline's color is a mix that depends on
  // where exactly the outline crosses the pixel, which no warp reproduces.
  bool mark_silhouettes = false;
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
