#include "render/clip.h"

#include <cmath>
#include <limits>

#include "base/text.h"

namespace ibrac {

Status check_clip(const ClipSettings& c) {
  static const char* kAxis[3] = {"x", "y", "z"};
  if (c.box) {
    for (int a = 0; a < 3; ++a) {
      const double lo = c.box_lo[a], hi = c.box_hi[a];
      if (!(lo >= 0 && lo <= 1 && hi >= 0 && hi <= 1))
        return invalid_argument(std::string("box: ") + kAxis[a] + "0 and " + kAxis[a] +
                                "1 must be in [0, 1], got " + number_text(lo) + " and " +
                                number_text(hi));
      if (!(lo < hi))
        return invalid_argument(std::string("box: ") + kAxis[a] + "0 " + number_text(lo) +
                                " is not below " + kAxis[a] + "1 " + number_text(hi));
    }
  }
  if (c.plane) {
    const double len = length(c.normal);
    if (!std::isfinite(len) || !(len > 1e-12) || !(len < 1e12))
      return invalid_argument("plane: the normal must be finite and not zero");
    if (!(c.offset >= -1 && c.offset <= 1))
      return invalid_argument(
          "plane: the offset must be in [-1, 1] (times the bounding radius), got " +
          number_text(c.offset));
  }
  return Status::Ok();
}

std::string clip_text(const ClipSettings& c) {
  if (!c.any()) return "none";
  std::string s;
  const auto vec = [](const Vec3& v) {
    return number_text(v.x) + "," + number_text(v.y) + "," + number_text(v.z);
  };
  if (c.box) s += "box " + vec(c.box_lo) + "," + vec(c.box_hi);
  if (c.plane)
    s += std::string(c.box ? "; " : "") + "plane " + vec(c.normal) + "," + number_text(c.offset);
  return s;
}

ClipRegion::ClipRegion(const ClipSettings& c, const Aabb& model) {
  const Aabb m = model.empty() ? Aabb{{-1, -1, -1}, {1, 1, 1}} : model;
  if (c.box) {
    has_box_ = true;
    const Vec3 e = m.extent();
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      // The ends of the fractions are the model's own bounds exactly, so that 0..1 keeps all.
      lo[a] = c.box_lo[a] <= 0 ? m.lo[a] : m.lo[a] + e[a] * c.box_lo[a];
      hi[a] = c.box_hi[a] >= 1 ? m.hi[a] : m.lo[a] + e[a] * c.box_hi[a];
    }
    box_.lo = {lo[0], lo[1], lo[2]};
    box_.hi = {hi[0], hi[1], hi[2]};
  }
  if (c.plane) {
    has_plane_ = true;
    normal_ = normalize(c.normal);
    level_ = dot(normal_, m.center()) + c.offset * m.radius();
  }
}

bool ClipRegion::clip_ray(const Vec3& o, const Vec3& d, double* t0, double* t1) const {
  double lo = *t0, hi = *t1;
  if (has_box_ && !clip_ray_to_box(box_, o, d, lo, hi, &lo, &hi)) return false;
  if (has_plane_) {
    const double start = dot(normal_, o) - level_;  // > 0: the origin is on the removed side
    const double rate = dot(normal_, d);
    if (rate == 0) {
      if (start > 0) return false;
    } else {
      const double t = -start / rate;  // where the ray crosses the plane
      if (rate > 0) {
        hi = std::min(hi, t);
      } else {
        lo = std::max(lo, t);
      }
    }
  }
  if (!(lo <= hi)) return false;
  *t0 = lo;
  *t1 = hi;
  return true;
}

}  // namespace ibrac
