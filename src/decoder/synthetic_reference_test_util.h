// For the decoder's tests that need a reference but no renderer: the reference a decoder would
// hold after an I-frame of a scene given by what each of the camera's pixels sees.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>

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

// A w x h reference of random depth codes in bounds [-1, 1]^3 (12 bits, background `background`):
// a third of the pixels background, a sixth of those marked translucent by their colour
// (1, 2, 3), so that R_I for a moved camera gives every class, with and without estimates. The
// colours of the surfaces are random in red (`red_levels` of them, 60 apart: few levels give the
// residual's neighbours equal values, many give them all different; 0: any byte).
inline Reference random_depth_reference(int w, int h, uint32_t seed, Rgb8 background,
                                        int red_levels = 0) {
  std::mt19937 rng(seed);
  Reference r;
  r.camera = look_at({0.3, 0.2, 4}, {0, 0, 0}, {0, 1, 0}, w, w, h);
  r.color = ColorImage(w, h, background);
  r.depth_code.resize(static_cast<size_t>(w) * h);
  for (size_t i = 0; i < r.depth_code.size(); ++i) {
    const uint32_t k = rng() % 6;
    r.depth_code[i] = k < 2 ? 0 : static_cast<uint16_t>(1500 + rng() % 1000 + (i % 97) * 8);
    if (k == 1) r.color.pixels[i] = Rgb8{1, 2, 3};
    if (k > 1) {
      const uint32_t red = red_levels > 0 ? rng() % static_cast<uint32_t>(red_levels) * 60 : rng();
      r.color.pixels[i] = Rgb8{static_cast<uint8_t>(red), 80, 90};
    }
  }
  finish_reference(Aabb{{-1, -1, -1}, {1, 1, 1}}, background, 12, &r);
  return r;
}

}  // namespace ibrac::testing
