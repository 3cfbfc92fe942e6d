// The near-lossless quantizer of an 8-bit color channel (bitstream.md section 5.5), as JPEG-LS
// does it: the prediction error is quantized inside the prediction loop, so that encoder and
// decoder predict from the same reconstructed values, and every reconstructed channel lies
// within +-near of the truth. near = 0 is exactly the lossless coding of version 1 (the error
// taken modulo 256 into -128..127). Integer-only, the same on every platform (section 9).
#pragma once

#include <cstdint>

namespace ibrac {

// The largest `near` a stream may carry (section 2). At 16 a channel keeps 256 / 33, about 8
// levels where its prediction misses, and the error bound alone allows 24 dB: far below what
// any use of this codec wants, while 0..16 leaves room to measure past the useful range.
inline constexpr int kMaxNear = 16;

// One channel's quantizer for a given near: step = 2 near + 1; errors are reduced modulo
// `range` steps into -(range / 2) .. (range - 1) / 2, so that no coded value is larger than
// the channel's levels need.
struct NearQuantizer {
  int near = 0;
  int step = 1;
  int range = 256;  // floor((255 + 2 near) / step) + 1

  explicit NearQuantizer(int n = 0) : near(n), step(2 * n + 1), range((255 + 2 * n) / step + 1) {}

  // Encoder: the coded value for truth t and prediction p (both 0..255).
  int quantize(int t, int p) const {
    const int e = t - p;
    int q = e >= 0 ? (e + near) / step : -((near - e) / step);
    if (q < 0) q += range;
    if (q >= (range + 1) / 2) q -= range;
    return q;
  }

  // Both sides: the reconstructed channel for coded value q and prediction p. Within +-near of
  // the truth that quantize() coded q from. Any q a stream holds gives a channel in 0..255; for
  // near = 0 exactly version 1's (p + q) mod 256, also for values no encoder writes.
  int reconstruct(int q, int p) const {
    if (near == 0) return (p + q) & 255;
    int v = p + q * step;
    if (v < -near) v += range * step;
    if (v > 255 + near) v -= range * step;
    return v < 0 ? 0 : (v > 255 ? 255 : v);
  }

  // The coded value's error in channel units (q times the step): what red and blue add to
  // their predictions from green's (sections 5.3, 5.4). For near = 0 this is q itself.
  int scaled(int q) const { return q * step; }
};

}  // namespace ibrac
