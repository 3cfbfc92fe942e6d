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

std::vector<size_t> place_references_around(const std::vector<Camera>& cameras, const Vec3& center,
                                            double max_angle) {
  std::vector<size_t> refs;
  const size_t n = cameras.size();
  if (n == 0) return refs;
  refs.push_back(0);
  if (!(max_angle > 0)) {
    if (n > 1) refs.push_back(n - 1);
    return refs;
  }
  while (refs.back() + 1 < n) {
    const size_t from = refs.back();
    size_t to = from + 1;
    while (to + 1 < n &&
           view_change_degrees(cameras[from], cameras[to + 1], center) <= 2 * max_angle)
      ++to;
    refs.push_back(to);
  }
  return refs;
}

std::vector<CodingStep> two_reference_order(const std::vector<Camera>& cameras, const Vec3& center,
                                            const std::vector<size_t>& references) {
  using Kind = CodingStep::Kind;
  std::vector<CodingStep> steps;
  if (references.empty()) return steps;
  steps.push_back({Kind::kReference, references[0], 0, {}});
  for (size_t k = 0; k + 1 < references.size(); ++k) {
    const size_t a = references[k], b = references[k + 1];
    const uint8_t slot_a = static_cast<uint8_t>(k % 2), slot_b = static_cast<uint8_t>(1 - k % 2);
    steps.push_back({Kind::kHiddenReference, b, slot_b, {}});
    for (size_t f = a + 1; f < b; ++f) {
      const bool b_first = view_change_degrees(cameras[b], cameras[f], center) <
                           view_change_degrees(cameras[a], cameras[f], center);
      steps.push_back(
          {Kind::kPredicted, f, 0,
           b_first ? std::vector<uint8_t>{slot_b, slot_a} : std::vector<uint8_t>{slot_a, slot_b}});
    }
    steps.push_back({Kind::kPredicted, b, 0, {slot_b}});
  }
  return steps;
}

}  // namespace ibrac
