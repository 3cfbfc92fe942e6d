#include "render/model_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "base/check.h"

namespace ibrac {

void render_pixels(const ModelRenderer& renderer, const Camera& camera,
                   std::span<const uint32_t> indices, std::span<RenderSample> out) {
  IBRAC_CHECK_EQ(indices.size(), out.size());
  const uint32_t w = static_cast<uint32_t>(camera.width);
  // Small grains: pixel costs vary a lot (empty space against dense tissue).
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, indices.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          const uint32_t idx = indices[i];
          out[i] =
              renderer.render_pixel(camera, static_cast<int>(idx % w), static_cast<int>(idx / w));
        }
      });
}

bool render_frame(const ModelRenderer& renderer, const Camera& camera, ColorImage* color,
                  DepthImage* depth, const std::atomic<bool>* cancel,
                  std::vector<uint8_t>* view_dependent) {
  const int w = camera.width, h = camera.height;
  if (color) *color = ColorImage(w, h);
  if (depth) *depth = DepthImage(w, h, kBackgroundDepth);
  if (view_dependent) view_dependent->assign(static_cast<size_t>(w) * h, 0);
  return render_rows(renderer, camera, 0, h, color, depth, view_dependent, cancel);
}

bool render_rows(const ModelRenderer& renderer, const Camera& camera, int y0, int y1,
                 ColorImage* color, DepthImage* depth, std::vector<uint8_t>* view_dependent,
                 const std::atomic<bool>* cancel) {
  tbb::parallel_for(tbb::blocked_range<int>(y0, y1, 1), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) {
      if (cancel && cancel->load(std::memory_order_relaxed)) return;
      render_row(renderer, camera, y, color, depth, view_dependent);
    }
  });
  return !(cancel && cancel->load());
}

void render_row(const ModelRenderer& renderer, const Camera& camera, int y, ColorImage* color,
                DepthImage* depth, std::vector<uint8_t>* view_dependent) {
  const int w = camera.width;
  for (int x = 0; x < w; ++x) {
    const RenderSample s = renderer.render_pixel(camera, x, y);
    if (color) color->at(x, y) = s.color;
    if (depth) depth->at(x, y) = s.depth;
    if (view_dependent) (*view_dependent)[static_cast<size_t>(y) * w + x] = s.view_dependent;
  }
}

}  // namespace ibrac
