// UpAxis: which axis of a data set points up, and the rotation that stands it upright.
//
// ibrac's world has +y up and +z towards the default camera. Data often comes Z-up (CAD, STL)
// or X-up; --up names the data's up axis, and every renderer turns its data by rotation() so
// that this axis becomes world +y. The rotations are proper (no mirroring) and map a Z-up
// model's front (-y, the usual CAD convention) to +z, towards the camera.
// Standard library only.
#pragma once

#include <optional>
#include <string>

#include "base/vec3.h"

namespace ibrac {

enum class UpAxis { kPlusX, kMinusX, kPlusY, kMinusY, kPlusZ, kMinusZ };

// A signed permutation: world axis j gets sign[j] * data axis source[j].
struct AxisRotation {
  int source[3] = {0, 1, 2};
  int sign[3] = {1, 1, 1};

  Vec3 apply(const Vec3& p) const {
    return {sign[0] * p[source[0]], sign[1] * p[source[1]], sign[2] * p[source[2]]};
  }
  bool identity() const {
    return source[0] == 0 && source[1] == 1 && source[2] == 2 && sign[0] == 1 && sign[1] == 1 &&
           sign[2] == 1;
  }
};

inline AxisRotation rotation(UpAxis up) {
  switch (up) {
    case UpAxis::kPlusY:
      return {{0, 1, 2}, {1, 1, 1}};
    case UpAxis::kMinusY:  // half a turn around x
      return {{0, 1, 2}, {1, -1, -1}};
    case UpAxis::kPlusZ:  // (x, y, z) -> (x, z, -y)
      return {{0, 2, 1}, {1, 1, -1}};
    case UpAxis::kMinusZ:  // (x, y, z) -> (x, -z, y)
      return {{0, 2, 1}, {1, -1, 1}};
    case UpAxis::kPlusX:  // (x, y, z) -> (-y, x, z)
      return {{1, 0, 2}, {-1, 1, 1}};
    case UpAxis::kMinusX:  // (x, y, z) -> (y, -x, z)
      return {{1, 0, 2}, {1, -1, 1}};
  }
  return {};
}

// "x", "-x", "+x", "y", ... ; nullopt for anything else.
inline std::optional<UpAxis> parse_up_axis(const std::string& text) {
  std::string t = text;
  if (!t.empty() && t[0] == '+') t = t.substr(1);
  if (t == "x") return UpAxis::kPlusX;
  if (t == "-x") return UpAxis::kMinusX;
  if (t == "y") return UpAxis::kPlusY;
  if (t == "-y") return UpAxis::kMinusY;
  if (t == "z") return UpAxis::kPlusZ;
  if (t == "-z") return UpAxis::kMinusZ;
  return std::nullopt;
}

inline const char* up_axis_name(UpAxis up) {
  switch (up) {
    case UpAxis::kPlusX:
      return "x";
    case UpAxis::kMinusX:
      return "-x";
    case UpAxis::kPlusY:
      return "y";
    case UpAxis::kMinusY:
      return "-y";
    case UpAxis::kPlusZ:
      return "z";
    case UpAxis::kMinusZ:
      return "-z";
  }
  return "y";
}

}  // namespace ibrac
