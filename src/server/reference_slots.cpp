#include "server/reference_slots.h"

#include "base/check.h"
#include "encoder/encoder.h"

namespace ibrac::server {

uint8_t slot_for_new_reference(std::span<const Camera* const> held, const Camera& camera,
                               const Vec3& center) {
  IBRAC_CHECK(!held.empty());
  for (size_t s = 0; s < held.size(); ++s)
    if (!held[s]) return static_cast<uint8_t>(s);
  size_t far = 0;
  double far_degrees = -1;
  for (size_t s = 0; s < held.size(); ++s) {
    const double d = view_change_degrees(*held[s], camera, center);
    if (d > far_degrees) {
      far_degrees = d;
      far = s;
    }
  }
  return static_cast<uint8_t>(far);
}

}  // namespace ibrac::server
