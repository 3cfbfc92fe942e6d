// Section 6.8 of docs/bitstream.md.
#include "decoder/view_dependent.h"

#include <algorithm>
#include <cmath>

#include "decoder/possible_hits.h"

namespace ibrac {

bool any_view_dependent(const Reference& ref) {
  return std::any_of(ref.view_dependent.begin(), ref.view_dependent.end(),
                     [](uint8_t f) { return f != 0; });
}

bool view_dependent_hit(const Reference& ref, const ReferenceProjection& proj, const Camera& camera,
                        int x, int y, double depth) {
  const int w = ref.color.width, h = ref.color.height;
  // The estimated point in the reference's homogeneous coordinates, h0 + t*h1 (6.2).
  const Vec3 c = camera.position - proj.position;
  const Vec3 d = camera.pixel_ray(x, y);
  const double hx = dot(c, proj.row_x) + depth * dot(d, proj.row_x);
  const double hy = dot(c, proj.row_y) + depth * dot(d, proj.row_y);
  const double hw = dot(c, proj.row_w) + depth * dot(d, proj.row_w);
  // A definite hit lies in front of the reference (6.2); anything else cannot be placed.
  if (!(hw > 0)) return true;
  const double u = hx / hw, v = hy / hw;
  if (!std::isfinite(u) || !std::isfinite(v)) return true;
  // The four pixels of 6.6 around (u, v), those inside the image.
  const double x0 = std::floor(u - 0.5), y0 = std::floor(v - 0.5);
  for (int j = 0; j < 2; ++j) {
    const double yy = y0 + j;
    if (yy < 0 || yy >= h) continue;
    for (int i = 0; i < 2; ++i) {
      const double xx = x0 + i;
      if (xx < 0 || xx >= w) continue;
      if (ref.view_dependent[static_cast<size_t>(yy) * w + static_cast<size_t>(xx)]) return true;
    }
  }
  return false;
}

void apply_view_dependent(const Reference& ref, const Camera& camera, Extraction* ex) {
  if (camera == ref.camera || !any_view_dependent(ref)) return;
  const ReferenceProjection proj(ref.camera);
  demote_definite_hits(ex, PossibleReason::kViewDependent, [&](int x, int y, size_t i) {
    return view_dependent_hit(ref, proj, camera, x, y, ex->depth[i]);
  });
}

}  // namespace ibrac
