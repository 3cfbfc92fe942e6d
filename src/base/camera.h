// Camera: the pinhole camera that encoder and decoder share, given as exact numbers.
//
// The stream carries position, an orthonormal basis and a focal scale in pixels, never angles,
// so the decoder needs no sin/cos (docs/paper-notes.md, determinism rules). Conventions, used
// everywhere:
// - pixel (x, y) has its center at (x + 0.5, y + 0.5); y grows downwards; row-major index
//   y * width + x.
// - a world point X has view coordinates (dot(X-C, right), dot(X-C, up), dot(X-C, forward)) and
//   projects to u = width/2 + focal * xv / zv, v = height/2 - focal * yv / zv.
// - ray_direction() is scaled so that dot(d, forward) == 1: the ray parameter t of a point
//   C + t*d is its view depth zv. Every depth in ibrac is this view depth.
// Standard library only.
#pragma once

#include <cstdint>

#include "base/vec3.h"

namespace ibrac {

struct Camera {
  int width = 0;
  int height = 0;
  Vec3 position;
  Vec3 right{1, 0, 0};
  Vec3 up{0, 1, 0};
  Vec3 forward{0, 0, -1};
  double focal = 1;  // pixels per unit of xv/zv

  // Direction through image point (px, py), pixel units; dot(result, forward) == 1.
  Vec3 ray_direction(double px, double py) const {
    const double a = (px - 0.5 * width) / focal;
    const double b = (0.5 * height - py) / focal;
    return forward + right * a + up * b;
  }
  Vec3 pixel_ray(int x, int y) const { return ray_direction(x + 0.5, y + 0.5); }

  // View coordinates of a world point.
  Vec3 to_view(const Vec3& p) const {
    const Vec3 q = p - position;
    return {dot(q, right), dot(q, up), dot(q, forward)};
  }

  bool operator==(const Camera& o) const {
    return width == o.width && height == o.height && position == o.position && right == o.right &&
           up == o.up && forward == o.forward && focal == o.focal;
  }
};

// A camera at `eye` looking at `target`; `up_hint` need not be orthogonal. Uses sqrt only.
inline Camera look_at(const Vec3& eye, const Vec3& target, const Vec3& up_hint, double focal,
                      int width, int height) {
  Camera c;
  c.width = width;
  c.height = height;
  c.position = eye;
  c.forward = normalize(target - eye);
  c.right = normalize(cross(c.forward, up_hint));
  c.up = cross(c.right, c.forward);
  c.focal = focal;
  return c;
}

}  // namespace ibrac
