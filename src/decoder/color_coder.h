// One pixel's RGB8 color against a prediction, shared by the intra model (bitstream.md 5.3) and
// the residual model (5.4): green's error first, then red and blue predicted with green's error
// added (inter-channel decorrelation), each in a context of how large green's coded error was.
// Every error passes the near-lossless quantizer of section 5.5 (near = 0: lossless).
#pragma once

#include <cstdint>
#include <cstdlib>

#include "base/image.h"
#include "decoder/near_quantizer.h"
#include "decoder/pixel_predict.h"
#include "decoder/value_model.h"

namespace ibrac {

// 0 if green's coded error is 0, 1 if its magnitude is at most 4, else 2.
inline int green_error_bucket(int e) {
  e = e < 0 ? -e : e;
  return e == 0 ? 0 : (e <= 4 ? 1 : 2);
}

// The per-channel predictions of one pixel (each 0..255) before green's error is added.
struct ChannelPrediction {
  int r, g, b;
};

// Codes (encoder: `t` is the truth) or decodes one color; returns the reconstructed color,
// which both sides then predict from. `red` and `blue` are indexed by green_error_bucket().
template <class C>
Rgb8 code_color(C& c, const NearQuantizer& nq, SignedModel& green, SignedModel* red,
                SignedModel* blue, const ChannelPrediction& p, Rgb8 t, bool* corrupt) {
  const int qg = code_signed(c, green, nq.quantize(t.g, p.g), corrupt);
  const int g = nq.reconstruct(qg, p.g);
  const int gb = green_error_bucket(qg);
  const int eg = nq.scaled(qg);
  const int pr = clamp8(p.r + eg), pb = clamp8(p.b + eg);
  const int qr = code_signed(c, red[gb], nq.quantize(t.r, pr), corrupt);
  const int qb = code_signed(c, blue[gb], nq.quantize(t.b, pb), corrupt);
  return Rgb8{static_cast<uint8_t>(nq.reconstruct(qr, pr)), static_cast<uint8_t>(g),
              static_cast<uint8_t>(nq.reconstruct(qb, pb))};
}

}  // namespace ibrac
