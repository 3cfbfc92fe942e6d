// ModelRenderer: R_M of the paper, the ray caster only the server has.
//
// A model renderer is a pure function of (data set, settings, camera, pixel): render_pixel()
// for one pixel gives exactly the value that pixel has in a full frame, whatever thread or order
// computes it (docs/paper-notes.md, "What the model renderer must be"). Random sampling is seeded
// by pixel and camera only. The encoder relies on this to render only the residual pixels.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "base/vec3.h"
#include "render/clip.h"

namespace ibrac {

struct RenderSample {
  Rgb8 color;
  float depth = kBackgroundDepth;  // view depth (base/camera.h); kBackgroundDepth if nothing
  // The color depends on the view direction more than a warp can follow (a mirror reflection,
  // a strong specular highlight): references carry it so that R_I renders such pixels
  // (docs/bitstream.md 6.8). Renderers that cannot tell leave it false.
  bool view_dependent = false;
};

class ModelRenderer {
 public:
  virtual ~ModelRenderer() = default;
  // Everything the renderer can show lies inside this box (it travels in the stream header).
  virtual Aabb bounds() const = 0;
  // What the default camera frames: the bounds, unless part of them is only a stage for the
  // model (a mesh file's floor, which would make the part look small).
  virtual Aabb framing_bounds() const { return bounds(); }
  virtual Rgb8 background() const = 0;
  // Renders pixel (x, y) of `camera`'s image. Thread-safe and deterministic.
  virtual RenderSample render_pixel(const Camera& camera, int x, int y) const = 0;
  // One line for logs: "volume 128x128x84 uint8, tf=ct-bone, step 0.5".
  virtual std::string describe() const = 0;
  // The clip this renderer applies (render/clip.h).
  virtual ClipSettings clip() const = 0;
  // Builds now what render_pixel() would build on first use under a lock (a volume's
  // pre-integrated table rows): threads of the OS's idle class render rows too
  // (server/idle_references.h), and one preempted while it held such a lock would stall every
  // thread of a frame that needs the same row, for as long as the machine is busy.
  virtual void build_lazy_state() const {}
  // The same model with `clip` instead (fails when check_clip() does): the data, and what the
  // renderer built from it where it can, are shared, not loaded or copied again.
  virtual StatusOr<std::shared_ptr<const ModelRenderer>> with_clip(
      const ClipSettings& clip) const = 0;
};

// Renders the listed pixels (row-major indices) on all cores; out.size() == indices.size().
void render_pixels(const ModelRenderer& renderer, const Camera& camera,
                   std::span<const uint32_t> indices, std::span<RenderSample> out);

// Renders every pixel of the camera's image on all cores. With `cancel`, rows not yet started
// when it becomes true are skipped and the function returns false (the images are then
// incomplete); a full render takes long enough (0.1-1 s) that a server must be able to stop it.
// `view_dependent`, if given, receives RenderSample::view_dependent per pixel (row-major, 0/1).
bool render_frame(const ModelRenderer& renderer, const Camera& camera, ColorImage* color,
                  DepthImage* depth, const std::atomic<bool>* cancel = nullptr,
                  std::vector<uint8_t>* view_dependent = nullptr);

// Rows [y0, y1) of what render_frame gives, into images the caller has sized for `camera`
// (`view_dependent` as render_frame fills it, w * h): a frame rendered in bands of rows, in any
// order, is the frame render_frame renders. With `cancel`, as render_frame; false if cancelled.
bool render_rows(const ModelRenderer& renderer, const Camera& camera, int y0, int y1,
                 ColorImage* color, DepthImage* depth, std::vector<uint8_t>* view_dependent,
                 const std::atomic<bool>* cancel = nullptr);

// Row y of what render_frame gives, on the calling thread alone (no TBB): for threads that
// must not take work from the shared arena, such as server/idle_references.h's.
void render_row(const ModelRenderer& renderer, const Camera& camera, int y, ColorImage* color,
                DepthImage* depth, std::vector<uint8_t>* view_dependent);

}  // namespace ibrac
