// Small integer helpers shared by the intra and residual models: the LOCO-I median edge
// detector, wrap-around color errors, and context buckets. Integer-only (bitstream.md 5).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdlib>

namespace ibrac {

// LOCO-I / JPEG-LS median edge detector.
inline int med_predict(int w, int n, int nw) {
  const int mx = std::max(w, n), mn = std::min(w, n);
  if (nw >= mx) return mn;
  if (nw <= mn) return mx;
  return w + n - nw;
}

// A color error modulo 256, mapped to [-128, 127].
inline int wrap8(int e) {
  e &= 255;
  return e >= 128 ? e - 256 : e;
}

inline int clamp8(int v) {
  return v < 0 ? 0 : (v > 255 ? 255 : v);
}

// Activity buckets: 0, 1-2, 3-6, 7-14, 15-30, 31+ -> 0..5.
inline int activity_bucket(int a) {
  if (a <= 0) return 0;
  if (a <= 2) return 1;
  if (a <= 6) return 2;
  if (a <= 14) return 3;
  if (a <= 30) return 4;
  return 5;
}
inline constexpr int kActivityBuckets = 6;

// Buckets for 16-bit depth-code gradients: 0, 1-3, 4-15, 16-63, 64-255, 256+.
inline int depth_activity_bucket(int a) {
  if (a <= 0) return 0;
  if (a <= 3) return 1;
  if (a <= 15) return 2;
  if (a <= 63) return 3;
  if (a <= 255) return 4;
  return 5;
}

}  // namespace ibrac
