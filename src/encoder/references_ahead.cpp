#include "encoder/references_ahead.h"

#include "encoder/encoder.h"

namespace ibrac {
namespace {

// True when every frame of [first, last] is within `max_angle` of frame `reference`.
bool serves_all(const std::vector<Camera>& cameras, const Vec3& center, double max_angle,
                size_t reference, size_t first, size_t last) {
  for (size_t k = first; k <= last; ++k)
    if (view_change_degrees(cameras[reference], cameras[k], center) > max_angle) return false;
  return true;
}

}  // namespace

std::vector<PlacedReference> place_references_centered(const std::vector<Camera>& cameras,
                                                       const Vec3& center, double max_angle) {
  std::vector<PlacedReference> windows;
  if (!(max_angle > 0)) return windows;
  const size_t n = cameras.size();
  for (size_t first = 0; first < n;) {
    PlacedReference w;
    w.first_frame = first;
    w.reference_frame = first;
    while (
        w.reference_frame + 1 < n &&
        serves_all(cameras, center, max_angle, w.reference_frame + 1, first, w.reference_frame + 1))
      ++w.reference_frame;
    w.last_frame = w.reference_frame;
    while (w.last_frame + 1 < n &&
           view_change_degrees(cameras[w.reference_frame], cameras[w.last_frame + 1], center) <=
               max_angle)
      ++w.last_frame;
    windows.push_back(w);
    first = w.last_frame + 1;
  }
  return windows;
}

}  // namespace ibrac
