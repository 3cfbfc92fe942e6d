// Vec3: the double-precision 3-vector of all geometry, and Aabb, the scene's bounding box.
//
// Only +, -, *, / and sqrt are used, which IEEE 754 rounds exactly, so native and WebAssembly
// builds agree bit for bit (docs/bitstream.md, section 9). Standard library only.
#pragma once

#include <algorithm>
#include <cmath>

namespace ibrac {

struct Vec3 {
  double x = 0, y = 0, z = 0;

  constexpr Vec3() = default;
  constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}

  constexpr Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  Vec3& operator*=(double s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  constexpr bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};

constexpr Vec3 operator*(double s, const Vec3& v) {
  return v * s;
}
constexpr double dot(const Vec3& a, const Vec3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
constexpr Vec3 mul(const Vec3& a, const Vec3& b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}
inline double length(const Vec3& v) {
  return std::sqrt(dot(v, v));
}
inline Vec3 normalize(const Vec3& v) {
  return v / length(v);
}
inline Vec3 vmin(const Vec3& a, const Vec3& b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
inline Vec3 vmax(const Vec3& a, const Vec3& b) {
  return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}

// Axis-aligned box; empty when lo > hi on any axis.
struct Aabb {
  Vec3 lo{1e300, 1e300, 1e300};
  Vec3 hi{-1e300, -1e300, -1e300};

  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  void extend(const Vec3& p) {
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  Vec3 center() const { return (lo + hi) * 0.5; }
  Vec3 extent() const { return hi - lo; }
  double radius() const { return 0.5 * length(hi - lo); }
  bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
};

// Clips the ray o + t*d to the box: the parameter interval [t0, t1] inside it, intersected with
// [t_min, t_max]. Returns false when the ray misses. Slab method; divisions by zero components
// give +-inf, which the comparisons handle. The same arithmetic runs on encoder and decoder.
inline bool clip_ray_to_box(const Aabb& box, const Vec3& o, const Vec3& d, double t_min,
                            double t_max, double* t0, double* t1) {
  double lo_t = t_min, hi_t = t_max;
  for (int axis = 0; axis < 3; ++axis) {
    const double oa = o[axis], da = d[axis];
    const double blo = box.lo[axis], bhi = box.hi[axis];
    if (da == 0.0) {
      if (oa < blo || oa > bhi) return false;
      continue;
    }
    double ta = (blo - oa) / da, tb = (bhi - oa) / da;
    if (ta > tb) std::swap(ta, tb);
    lo_t = std::max(lo_t, ta);
    hi_t = std::min(hi_t, tb);
  }
  if (!(lo_t <= hi_t)) return false;
  *t0 = lo_t;
  *t1 = hi_t;
  return true;
}

}  // namespace ibrac
