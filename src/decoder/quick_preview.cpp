#include "decoder/quick_preview.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "base/check.h"
#include "decoder/decoder.h"

namespace ibrac {

Camera reduced_camera(const Camera& camera, int scale) {
  Camera c = camera;
  c.width = (camera.width + scale - 1) / scale;
  c.height = (camera.height + scale - 1) / scale;
  c.focal = camera.focal / scale;
  return c;
}

void reduce_reference(const Reference& ref, int scale, const WalkParams& params, Reference* out) {
  IBRAC_CHECK(scale >= 1);
  const int w = ref.color.width, h = ref.color.height;
  out->frame_number = ref.frame_number;
  out->camera = reduced_camera(ref.camera, scale);
  const int rw = out->camera.width, rh = out->camera.height;
  const size_t n = static_cast<size_t>(rw) * rh;
  out->color.width = rw;
  out->color.height = rh;
  out->color.pixels.resize(n);
  out->depth_code.resize(n);
  out->view_dependent.clear();
  for (int by = 0; by < rh; ++by)
    for (int bx = 0; bx < rw; ++bx) {
      const int x0 = bx * scale, y0 = by * scale;
      const int x1 = std::min(w, x0 + scale), y1 = std::min(h, y0 + scale);
      uint16_t code = 0;
      uint32_t r = 0, g = 0, b = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const size_t i = static_cast<size_t>(y) * w + x;
          code = std::max(code, ref.depth_code[i]);
          r += ref.color.pixels[i].r;
          g += ref.color.pixels[i].g;
          b += ref.color.pixels[i].b;
        }
      const uint32_t count = static_cast<uint32_t>((x1 - x0) * (y1 - y0));
      const size_t o = static_cast<size_t>(by) * rw + bx;
      out->depth_code[o] = code;
      out->color.pixels[o] = {static_cast<uint8_t>((r + count / 2) / count),
                              static_cast<uint8_t>((g + count / 2) / count),
                              static_cast<uint8_t>((b + count / 2) / count)};
    }
  finish_reference(params.bounds, params.background, params.depth_bits, out);
}

int nearest_camera(std::span<const Camera* const> cameras, const Camera& camera,
                   const Vec3& center) {
  int best = -1;
  double best_change = 0;
  for (size_t k = 0; k < cameras.size(); ++k) {
    if (!cameras[k]) continue;
    const double change = view_change_degrees(*cameras[k], camera, center);
    if (best < 0 || change < best_change) {
      best = static_cast<int>(k);
      best_change = change;
    }
  }
  return best;
}

Status quick_preview(const Reference& reduced, int scale, const WalkParams& params,
                     const Camera& camera, ColorImage* out) {
  if (scale < 1) return invalid_argument("preview scale must be at least 1");
  return preview_from_reference(reduced, params, reduced_camera(camera, scale), 1, out);
}

}  // namespace ibrac
