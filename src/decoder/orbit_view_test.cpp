// base/orbit_view.h: the sines within two ulps of a long double reference over the whole range
// of views, exact at multiples of 90 degrees, the camera of the protocol's formula; and one hash
// of the bits of many cameras, which tests/web/wasm_decode_test.js checks the WebAssembly build
// against (the page's Worker must find the server's camera bit for bit).
#include "base/orbit_view.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

namespace ibrac {
namespace {

// Distance in ulps between a double and a long double reference.
double ulps(double got, long double want) {
  const double w = static_cast<double>(want);
  const double ulp = std::nextafter(std::fabs(w), INFINITY) - std::fabs(w);
  return static_cast<double>(std::fabs(static_cast<long double>(got) - want) / ulp);
}

// The reference: the same exact reduction to within 45 degrees of a multiple of 90 (in long
// double, 11 more bits), so that near a zero its relative error stays at long double's.
struct Reference {
  long double sin, cos;
};
Reference reference(double degrees) {
  const long double q = std::floor(static_cast<long double>(degrees) / 90.0L + 0.5L);
  const long double x = (static_cast<long double>(degrees) - 90.0L * q) *
                        (3.14159265358979323846264338327950288L / 180.0L);
  const long double s = std::sin(x), c = std::cos(x);
  const long double k = q - 4.0L * std::floor(q / 4.0L);
  if (k == 0) return {s, c};
  if (k == 1) return {c, -s};
  if (k == 2) return {-s, -c};
  return {-c, s};
}

TEST(OrbitView, SineAndCosineWithinTwoUlps) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-1e6, 1e6), narrow(-400, 400);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double d = i % 2 ? wide(rng) : narrow(rng);
    const SinCos sc = sin_cos_degrees(d);
    const Reference want = reference(d);
    worst = std::max({worst, ulps(sc.sin, want.sin), ulps(sc.cos, want.cos)});
  }
  EXPECT_LE(worst, 2.0);
}

TEST(OrbitView, TangentOfHalfTheFieldOfViewWithinThreeUlps) {
  double worst = 0;
  for (double half = 2.5; half <= 60; half += 0.0137)
    worst = std::max(worst, ulps(tan_degrees(half), reference(half).sin / reference(half).cos));
  EXPECT_LE(worst, 3.0);
}

TEST(OrbitView, MultiplesOfNinetyDegreesAreExact) {
  for (int k = -8; k <= 8; ++k) {
    const SinCos sc = sin_cos_degrees(90.0 * k);
    const int q = ((k % 4) + 4) % 4;
    EXPECT_EQ(sc.sin, q == 1 ? 1.0 : q == 3 ? -1.0 : 0.0) << k;
    EXPECT_EQ(sc.cos, q == 0 ? 1.0 : q == 2 ? -1.0 : 0.0) << k;
  }
  EXPECT_TRUE(std::isnan(sin_cos_degrees(INFINITY).sin));
  EXPECT_TRUE(std::isnan(sin_cos_degrees(NAN).cos));
}

TEST(OrbitView, CameraIsTheProtocolsFormula) {
  const Vec3 target{0.5, -1, 2};
  const Camera c = orbit_view_camera(30, 20, 4, target, 40, 320, 240);
  const double a = 30 * M_PI / 180, e = 20 * M_PI / 180;
  const Vec3 eye =
      target + Vec3{std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)} * 4;
  const Camera want = look_at(eye, target, {0, 1, 0}, 120 / std::tan(20 * M_PI / 180), 320, 240);
  EXPECT_NEAR(c.position.x, want.position.x, 1e-14);
  EXPECT_NEAR(c.position.y, want.position.y, 1e-14);
  EXPECT_NEAR(c.position.z, want.position.z, 1e-14);
  EXPECT_NEAR(c.forward.x, want.forward.x, 1e-15);
  EXPECT_NEAR(c.right.z, want.right.z, 1e-15);
  EXPECT_NEAR(c.focal, want.focal, 1e-12);
  EXPECT_EQ(c.width, 320);
  EXPECT_EQ(c.height, 240);
}

// The views of the cross-build check: numbers a decimal literal and a division give exactly in
// C++ and JavaScript alike. tests/web/wasm_decode_test.js builds the same list.
struct View {
  double azimuth, elevation, distance, tx, ty, tz, fov;
};
View check_view(int i) {
  return {(i * 7919 % 720001) / 100.0 - 3600.0,
          (i * 104729 % 17801) / 100.0 - 89.0,
          0.25 + (i * 31 % 1000) / 64.0,
          (i % 7) / 8.0 - 0.375,
          (i % 5) / 4.0 - 0.5,
          (i % 3) / 2.0,
          5.0 + (i * 13 % 1151) / 10.0};
}

TEST(OrbitView, CameraBitsMatchTheWebAssemblyBuild) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a over the 13 numbers' bits, low byte first
  const auto mix = [&h](double v) {
    const uint64_t b = std::bit_cast<uint64_t>(v);
    for (int k = 0; k < 8; ++k) h = (h ^ ((b >> (8 * k)) & 0xff)) * 1099511628211ull;
  };
  for (int i = 0; i < 1000; ++i) {
    const View v = check_view(i);
    const Camera c =
        orbit_view_camera(v.azimuth, v.elevation, v.distance, {v.tx, v.ty, v.tz}, v.fov, 512, 384);
    for (const Vec3* p : {&c.position, &c.right, &c.up, &c.forward}) {
      mix(p->x);
      mix(p->y);
      mix(p->z);
    }
    mix(c.focal);
  }
  // The same constant is in tests/web/wasm_decode_test.js: a change of orbit_view.h that
  // changes a camera changes both.
  EXPECT_EQ(h, 0xe52625ff761bf955ull) << std::hex << h;
}

}  // namespace
}  // namespace ibrac
