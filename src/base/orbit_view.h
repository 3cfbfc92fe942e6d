// The camera of an orbit view (docs/protocol.md section 4.2), computed the same on every
// machine: the server builds the frame's camera with it and the WebAssembly decoder exports it,
// so that the page's Worker knows a frame's exact camera from the view it asked for before the
// frame arrives and can run R_I for it ahead (Decoder::predict, issue 10).
//
// libm's sin, cos and tan are not the same function everywhere (glibc's and emscripten's musl
// may differ in the last bit), so the sines here are polynomials in + - * / only, evaluated in
// a fixed order with no fused multiply-add (docs/bitstream.md section 9): sine and cosine within
// 1.6 ulps of the true value (most of it the one rounding of degrees to radians), the tangent
// (their quotient) within 2.7, on every angle a view may have (orbit_view_test.cpp). Standard
// library only.
#pragma once

#include <cmath>
#include <limits>

#include "base/camera.h"
#include "base/vec3.h"

namespace ibrac {

struct SinCos {
  double sin = 0, cos = 1;
};

namespace orbit_view_detail {

// Taylor polynomials about 0 on |x| <= pi/4 (the coefficients 1/n!, each a correctly rounded
// constant quotient: every factorial up to 18! is exact in a double). The first omitted term is
// below 2^-62 of the result there, so the error is the evaluation's roundings: Horner's scheme
// in z = x^2, the small terms first, the leading term added last (about 1 ulp).
inline double kernel_sin(double x) {
  const double z = x * x;
  double p = 1.0 / 355687428096000.0;  // 1/17!
  p = -1.0 / 1307674368000.0 + z * p;  // 1/15!
  p = 1.0 / 6227020800.0 + z * p;      // 1/13!
  p = -1.0 / 39916800.0 + z * p;       // 1/11!
  p = 1.0 / 362880.0 + z * p;          // 1/9!
  p = -1.0 / 5040.0 + z * p;           // 1/7!
  p = 1.0 / 120.0 + z * p;             // 1/5!
  p = -1.0 / 6.0 + z * p;              // 1/3!
  return x + (x * z) * p;
}

inline double kernel_cos(double x) {
  const double z = x * x;
  double p = -1.0 / 6402373705728000.0;  // 1/18!
  p = 1.0 / 20922789888000.0 + z * p;    // 1/16!
  p = -1.0 / 87178291200.0 + z * p;      // 1/14!
  p = 1.0 / 479001600.0 + z * p;         // 1/12!
  p = -1.0 / 3628800.0 + z * p;          // 1/10!
  p = 1.0 / 40320.0 + z * p;             // 1/8!
  p = -1.0 / 720.0 + z * p;              // 1/6!
  p = 1.0 / 24.0 + z * p;                // 1/4!
  // 1 - z/2 + z^2 p: the half of z is exact, and 1 - z/2 is at least 0.69 here, so its
  // rounding is the one the result has to carry anyway.
  return (1.0 - 0.5 * z) + (z * z) * p;
}

}  // namespace orbit_view_detail

// Sine and cosine of an angle in degrees. The reduction is exact: q = the nearest multiple of
// 90 degrees (floor is exact), r = degrees - 90 q (exact for |degrees| < 2^53, where both are
// multiples of the argument's ulp), so multiples of 90 degrees give exactly 0 and +-1, and
// only the conversion of r to radians rounds. Beyond 2^53 the reduction rounds too (the same
// everywhere; views stop at 10^6 degrees); a non-finite argument gives NaN.
inline SinCos sin_cos_degrees(double degrees) {
  if (!std::isfinite(degrees)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  const double q = std::floor(degrees / 90.0 + 0.5);
  const double r = degrees - 90.0 * q;
  const double x = r * (3.14159265358979323846 / 180.0);
  const double s = orbit_view_detail::kernel_sin(x), c = orbit_view_detail::kernel_cos(x);
  // The quadrant: q mod 4, exact for an integral q.
  const double quadrant = q - 4.0 * std::floor(q / 4.0);
  if (quadrant == 0) return {s, c};
  if (quadrant == 1) return {c, -s};
  if (quadrant == 2) return {-s, -c};
  return {-c, s};
}

// The tangent of an angle in degrees, as sine over cosine (infinite or huge at odd multiples
// of 90).
inline double tan_degrees(double degrees) {
  const SinCos sc = sin_cos_degrees(degrees);
  return sc.sin / sc.cos;
}

// Section 4.2's camera: eye = target + distance (cos e sin a, sin e, cos e cos a), look_at the
// target with +y up, focal = (height / 2) / tan(fov / 2). No check: a caller with untrusted
// numbers validates the view (server/protocol.h check_view, scene/camera_path.h make_camera)
// or the camera (decoder/record_framing.h framing::stream_camera_valid).
inline Camera orbit_view_camera(double azimuth_degrees, double elevation_degrees, double distance,
                                const Vec3& target, double fov_degrees, int width, int height) {
  const SinCos a = sin_cos_degrees(azimuth_degrees), e = sin_cos_degrees(elevation_degrees);
  const Vec3 dir{e.cos * a.sin, e.sin, e.cos * a.cos};
  const double focal = 0.5 * height / tan_degrees(0.5 * fov_degrees);
  return look_at(target + dir * distance, target, Vec3{0, 1, 0}, focal, width, height);
}

}  // namespace ibrac
