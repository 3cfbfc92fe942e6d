// For the decoder's tests that need a reference but no renderer: the reference a decoder would
// hold after an I-frame of a scene given by what each of the camera's pixels sees.
#pragma once

#include <cstddef>
#include <optional>

#include "base/camera.h"
#include "base/image.h"
#include "decoder/depth_mapping.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"

namespace ibrac::testing {

// What one pixel of the reference camera sees: its view depth (along a ray with
// dot(d, forward) == 1, as Camera::pixel_ray makes it), its colour, and whether the reference
// marks it view-dependent (section 6.8).
struct SurfaceSample {
  double depth;
  Rgb8 color;
  bool view_dependent = false;
};

// `see(x, y)` returns what pixel (x, y) of `cam` sees, or nothing (the background). With
// `view_flags`, the reference carries a view-dependent flag per pixel, else none. The depth is
// quantized as an I-frame's (params.depth_bits) and the reference finished as a decoder does.
template <class See>
Reference synthetic_reference(const Camera& cam, const WalkParams& params, See&& see,
                              bool view_flags = false) {
  Reference ref;
  ref.camera = cam;
  ref.color = ColorImage(cam.width, cam.height, params.background);
  const size_t n = static_cast<size_t>(cam.width) * cam.height;
  ref.depth_code.assign(n, 0);
  if (view_flags) ref.view_dependent.assign(n, 0);
  const DepthMapping m = depth_mapping_for(cam, params.bounds, params.depth_bits);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const std::optional<SurfaceSample> s = see(x, y);
      if (!s) continue;
      const size_t i = static_cast<size_t>(y) * cam.width + x;
      ref.color.pixels[i] = s->color;
      ref.depth_code[i] = quantize_depth(m, s->depth);
      if (view_flags) ref.view_dependent[i] = s->view_dependent ? 1 : 0;
    }
  finish_reference(params.bounds, params.background, params.depth_bits, &ref);
  return ref;
}

}  // namespace ibrac::testing
