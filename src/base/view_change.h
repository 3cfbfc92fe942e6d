// view_change_degrees: how far a camera has moved from a reference camera, the one measure the
// encoder's reference policy, the server's reference choice and the client's preview share.
// Standard library only. Not normative: no decoder output depends on it, but the encoder's
// choice of references does, so its operations stay as they are (the v1/v2 vectors were made
// with them).
#pragma once

#include <algorithm>
#include <cmath>

#include "base/camera.h"
#include "base/vec3.h"

namespace ibrac {

// The larger of the angle between the two viewpoints seen from `center` and the angle between
// the two view directions, plus the change in distance to `center` (|ln| of the ratio, as
// radians), in degrees. R_I's error grows with it, so it drives --max-angle.
inline double view_change_degrees(const Camera& reference, const Camera& camera,
                                  const Vec3& center) {
  const auto angle = [](const Vec3& a, const Vec3& b) {
    const double la = length(a), lb = length(b);
    if (!(la > 0) || !(lb > 0)) return 0.0;
    return std::acos(std::clamp(dot(a, b) / (la * lb), -1.0, 1.0));
  };
  const Vec3 a = reference.position - center, b = camera.position - center;
  const double turn = std::max(angle(a, b), angle(reference.forward, camera.forward));
  const double la = length(a), lb = length(b);
  const double zoom = la > 0 && lb > 0 ? std::fabs(std::log(lb / la)) : 0.0;
  return (turn + zoom) * 180.0 / 3.14159265358979323846;
}

}  // namespace ibrac
