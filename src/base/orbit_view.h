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

// fdlibm's kernels (k_sin.c, k_cos.c: minimax polynomials on |x| <= pi/4, error below 1 ulp),
// used here on |x| <= pi/4 plus a rounding.
inline double kernel_sin(double x) {
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  const double z = x * x;
  const double v = z * x;
  const double r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return x + v * (S1 + z * r);
}

inline double kernel_cos(double x) {
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double z = x * x;
  const double r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double hz = 0.5 * z;
  const double w = 1.0 - hz;
  return w + (((1.0 - w) - hz) + z * r);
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
