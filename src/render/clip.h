// Clipping (issue 12): an axis-aligned box and one free plane that cut part of a model away,
// so that what is inside can be seen (the brain inside a scanned head, the inside of a part).
// Both renderers honour it: a volume's rays are cut to the kept interval, a mesh's hits outside
// the kept region are skipped (for every ray: seen, shadows, reflections, occlusion).
//
// ClipSettings are relative to the model's own bounds (a volume's box; a mesh without its
// ground plane), so the same numbers mean the same cut in any data set; ClipRegion is the same
// region placed in world coordinates.
#pragma once

#include <string>

#include "base/status.h"
#include "base/vec3.h"

namespace ibrac {

struct ClipSettings {
  // The kept box, per axis as fractions of the model's bounds: 0 is the low side, 1 the high.
  bool box = false;
  Vec3 box_lo{0, 0, 0}, box_hi{1, 1, 1};
  // The plane keeps the points p with dot(n, p - c) <= offset * R: n the unit normal (it
  // points to the side cut away), c the center and R the bounding radius (half diagonal) of
  // the model's bounds. Offset 0 cuts through the center, 1 keeps everything, -1 nothing.
  bool plane = false;
  Vec3 normal{1, 0, 0};
  double offset = 0;

  bool any() const { return box || plane; }
  bool operator==(const ClipSettings&) const = default;
};

// Box fractions in [0, 1] with low < high on every axis; a finite, non-zero normal (it need not
// be of unit length); offset in [-1, 1]. Errors name the part ("box: x0 0.7 is not below x1 0.2").
Status check_clip(const ClipSettings& clip);

// "box 0,0,0,0.5,1,1; plane 1,0,0,0" or "none": for describe() lines and logs.
std::string clip_text(const ClipSettings& clip);

class ClipRegion {
 public:
  ClipRegion() = default;  // keeps everything
  // `clip` must pass check_clip(); `model` is what its fractions refer to.
  ClipRegion(const ClipSettings& clip, const Aabb& model);

  bool active() const { return has_box_ || has_plane_; }
  bool keeps(const Vec3& p) const {
    if (has_box_ && !box_.contains(p)) return false;
    return !has_plane_ || dot(normal_, p) <= level_;
  }
  // Narrows [*t0, *t1] of the ray o + t d to the part inside the kept region, which is convex,
  // so one interval. False when nothing of it is kept (then *t0, *t1 are unspecified).
  bool clip_ray(const Vec3& o, const Vec3& d, double* t0, double* t1) const;

 private:
  bool has_box_ = false, has_plane_ = false;
  Aabb box_;
  Vec3 normal_{1, 0, 0};  // unit
  double level_ = 0;      // kept: dot(normal_, p) <= level_
};

}  // namespace ibrac
