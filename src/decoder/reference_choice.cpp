#include "decoder/reference_choice.h"

#include <algorithm>

#include "base/check.h"
#include "base/view_change.h"

namespace ibrac {

ReferenceChoice choose_references(std::span<const Camera* const> held, const Camera& camera,
                                  const Vec3& center, double max_angle, int max_use) {
  IBRAC_CHECK(max_use >= 1);
  struct Held {
    double degrees;
    uint8_t slot;
  };
  std::vector<Held> near;
  for (size_t s = 0; s < held.size(); ++s)
    if (held[s])
      near.push_back({view_change_degrees(*held[s], camera, center), static_cast<uint8_t>(s)});
  // Nearest first; equal distances in slot order, so the choice never depends on the sort.
  std::sort(near.begin(), near.end(), [](const Held& a, const Held& b) {
    return a.degrees != b.degrees ? a.degrees < b.degrees : a.slot < b.slot;
  });
  ReferenceChoice c;
  if (near.empty()) return c;
  c.nearest_degrees = near[0].degrees;
  c.new_reference_due = max_angle > 0 && near[0].degrees > max_angle;
  c.slots.push_back(near[0].slot);
  for (size_t i = 1; i < near.size() && c.slots.size() < static_cast<size_t>(max_use); ++i)
    if (max_angle <= 0 || near[i].degrees <= max_angle) c.slots.push_back(near[i].slot);
  return c;
}

}  // namespace ibrac
