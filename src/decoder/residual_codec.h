// The P-frame residual model (bitstream.md section 5.4): the colors, and when the frame is kept
// as a reference its depth codes, of the possible-hit pixels in scan order, with no addresses.
//
// The decoder knows far more than a general-purpose compressor (docs/paper-notes.md): the
// extracted pixels all around each residual pixel (definite hits and misses are known for the
// whole frame before the residual is read) and the residual pixels already decoded. Each pixel
// is first offered as a copy of one of its known neighbours' distinct colors (synthetic images
// repeat exact colors); otherwise it is predicted by MED over its causal neighbours, or the
// median of whatever neighbours are known, and the error is coded as in intra_codec.h in a
// context of local activity. R_I's color estimate at a depth-jump crossing is not used for
// color: measured, it is the occluding edge's color and made the residual larger
// (docs/results.md); its depth estimate does predict the depth codes.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <vector>

#include "base/image.h"
#include "decoder/color_coder.h"
#include "decoder/near_quantizer.h"
#include "decoder/pixel_predict.h"
#include "decoder/value_model.h"

namespace ibrac {

struct ResidualModels {
  Prob copy[4][2];        // [palette size - 1][previous residual pixel was a copy]
  Prob copy_index[4][3];  // truncated unary over the palette
  // Color errors by activity only: a P-frame holds a few thousand residual pixels, too few to
  // fill finer contexts (splitting by neighbour count or estimate measured no gain).
  SignedModel green[kActivityBuckets];
  SignedModel red[kActivityBuckets][3];
  SignedModel blue[kActivityBuckets][3];
  Prob depth_background[4];
  SignedModel depth[2][kActivityBuckets];
};

// Everything both sides know before the residual: the frame as extracted, with per pixel
// whether it is known, R_I's estimate, and (for references) the depth codes of known pixels.
struct ResidualFrame {
  int width = 0, height = 0;
  Rgb8 background;
  std::vector<Rgb8>* color;     // extracted image; residual pixels get filled in
  std::vector<uint8_t>* known;  // 1 for definite hits and misses, set for coded pixels
  const std::vector<uint8_t>* has_estimate;
  const std::vector<uint16_t>* estimate_depth_code;  // quantized estimate where has_estimate
  std::vector<uint16_t>* depth_code;                 // null when depth is not coded
  uint32_t max_depth_code = 65535;
  // If set, at each residual pixel: bit k set when neighbour kNeighbourOrder[k] is known by the
  // time the pixel is coded (known_neighbour_mask), which residual_neighbours then reads
  // instead of testing bounds and `known` for each neighbour. Only for a frame whose residual
  // pixels are exactly its unknown pixels, in scan order (a P-frame's possible hits).
  const std::vector<uint8_t>* known_neighbours = nullptr;
};

// A residual pixel's 8-neighbourhood in the order W, N, NW, NE, E, SW, S, SE: the causal ones
// first, so the palette prefers them.
inline constexpr int kNeighbourOrder[8][2] = {{-1, 0}, {0, -1}, {-1, -1}, {1, -1},
                                              {1, 0},  {-1, 1}, {0, 1},   {1, 1}};
inline constexpr int kCausalNeighbours = 4;

// known_neighbours' bits for pixel (x, y) of a w x h frame whose residual pixels are exactly its
// unknown ones, coded in scan order: a causal neighbour inside the frame is known when (x, y) is
// coded (known from the start, or coded before it), a later one only if known from the start
// (`known_at_start(q)`, q its index).
template <class KnownAtStart>
uint8_t known_neighbour_mask(int w, int h, int x, int y, KnownAtStart known_at_start) {
  uint8_t mask = 0;
  for (int k = 0; k < 8; ++k) {
    const int xx = x + kNeighbourOrder[k][0], yy = y + kNeighbourOrder[k][1];
    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
    if (k < kCausalNeighbours || known_at_start(static_cast<size_t>(yy) * w + xx))
      mask = static_cast<uint8_t>(mask | (1u << k));
  }
  return mask;
}

inline int median_of(int* v, int n) {
  std::sort(v, v + n);
  return (n & 1) ? v[n / 2] : (v[n / 2 - 1] + v[n / 2] + 1) / 2;
}

// What the coder of one residual pixel knows of its 8-neighbourhood (section 5.4).
struct ResidualNeighbours {
  int rs[9], gs[9], bs[9], n = 0;  // colors of the known neighbours
  Rgb8 palette[4];                 // their distinct colors, causal ones first
  int palette_size = 0;
  int bg_neighbours = 0;  // known neighbours with depth code 0 (when depth is coded)
  int depth_neighbours[9], nd = 0;
};

// One known neighbour q into nb.
inline void add_residual_neighbour(const ResidualFrame& f, size_t q, ResidualNeighbours& nb) {
  const Rgb8 cq = (*f.color)[q];
  nb.rs[nb.n] = cq.r;
  nb.gs[nb.n] = cq.g;
  nb.bs[nb.n] = cq.b;
  ++nb.n;
  bool seen = false;
  for (int j = 0; j < nb.palette_size; ++j) seen = seen || nb.palette[j] == cq;
  if (!seen && nb.palette_size < 4) nb.palette[nb.palette_size++] = cq;
  if (f.depth_code) {
    const uint16_t dq = (*f.depth_code)[q];
    if (dq == 0)
      ++nb.bg_neighbours;
    else
      nb.depth_neighbours[nb.nd++] = dq;
  }
}

// Known neighbours in kNeighbourOrder. With f.known_neighbours, from pixel i's bits (the same
// neighbours, tested in parallel before the residual: predicted_frame.h); else each one's
// bounds and `known` are tested here (the plain twin, and any frame without the bits).
inline ResidualNeighbours residual_neighbours(const ResidualFrame& f, int x, int y) {
  const int w = f.width, h = f.height;
  ResidualNeighbours nb;
  if (f.known_neighbours) {
    const size_t i = static_cast<size_t>(y) * w + x;
    const unsigned mask = (*f.known_neighbours)[i];
    for (int k = 0; k < 8; ++k) {
      if (!((mask >> k) & 1u)) continue;
      const ptrdiff_t q = static_cast<ptrdiff_t>(i) + kNeighbourOrder[k][0] +
                          static_cast<ptrdiff_t>(kNeighbourOrder[k][1]) * w;
      add_residual_neighbour(f, static_cast<size_t>(q), nb);
    }
    return nb;
  }
  const std::vector<uint8_t>& known = *f.known;
  for (const auto& o : kNeighbourOrder) {
    const int xx = x + o[0], yy = y + o[1];
    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
    const size_t q = static_cast<size_t>(yy) * w + xx;
    if (!known[q]) continue;
    add_residual_neighbour(f, q, nb);
  }
  return nb;
}

// Whether every channel of a is within +-near of b's.
inline bool within_near(Rgb8 a, Rgb8 b, int near) {
  return std::abs(a.r - b.r) <= near && std::abs(a.g - b.g) <= near && std::abs(a.b - b.b) <= near;
}

// Copy mode: synthetic images repeat exact colors (flat background, flat shading), so first
// say whether the pixel equals one of the distinct known neighbour colors, and which. True
// with *out set if it does. The encoder takes the first exact match, else (near > 0) the first
// color within +-near of the truth in every channel, which the bound of 5.5 allows as well.
template <class C>
bool code_copy(C& c, ResidualModels& m, const ResidualNeighbours& nb, int last_copied, Rgb8 t,
               int near, Rgb8* out) {
  if (nb.palette_size == 0) return false;
  int match = -1;
  for (int j = 0; j < nb.palette_size && match < 0; ++j)
    if (nb.palette[j] == t) match = j;
  for (int j = 0; j < nb.palette_size && match < 0 && near > 0; ++j)
    if (within_near(nb.palette[j], t, near)) match = j;
  if (!c.bit(m.copy[nb.palette_size - 1][last_copied], match >= 0 ? 1 : 0)) return false;
  int index = 0;
  while (index + 1 < nb.palette_size &&
         c.bit(m.copy_index[nb.palette_size - 1][index], index < match ? 1 : 0))
    ++index;
  *out = nb.palette[index];
  return true;
}

// A color prediction and the local activity its error is coded in.
struct ColorPrediction {
  int r, g, b, spread = 0;
};

inline ColorPrediction predict_residual_color(const ResidualFrame& f, uint32_t i, int x, int y,
                                              ResidualNeighbours& nb, Rgb8 last) {
  const int w = f.width;
  const std::vector<Rgb8>& color = *f.color;
  const std::vector<uint8_t>& known = *f.known;
  const bool kw = x > 0 && known[i - 1], kn = y > 0 && known[i - w];
  const bool knw = x > 0 && y > 0 && known[i - w - 1];
  ColorPrediction p;
  if (kw && kn && knw) {
    // All three causal neighbours known: the median edge detector, as in smooth images.
    const Rgb8 W = color[i - 1], N = color[i - w], NW = color[i - w - 1];
    p.r = med_predict(W.r, N.r, NW.r);
    p.g = med_predict(W.g, N.g, NW.g);
    p.b = med_predict(W.b, N.b, NW.b);
    p.spread = std::abs(W.g - NW.g) + std::abs(N.g - NW.g);
  } else if (nb.n == 0) {
    p.r = last.r;
    p.g = last.g;
    p.b = last.b;
  } else {
    const int gmax = *std::max_element(nb.gs, nb.gs + nb.n);
    const int gmin = *std::min_element(nb.gs, nb.gs + nb.n);
    p.spread = gmax - gmin;
    p.r = median_of(nb.rs, nb.n);
    p.g = median_of(nb.gs, nb.n);
    p.b = median_of(nb.bs, nb.n);
  }
  return p;
}

// Green first, then red and blue predicted with green's error added, in contexts of the
// activity and of how large green's error was (color_coder.h), through the quantizer of 5.5.
template <class C>
Rgb8 code_color_error(C& c, ResidualModels& m, const NearQuantizer& nq, const ColorPrediction& p,
                      Rgb8 t, bool* corrupt) {
  const int a = activity_bucket(p.spread);
  return code_color(c, nq, m.green[a], m.red[a], m.blue[a], ChannelPrediction{p.r, p.g, p.b}, t,
                    corrupt);
}

// The depth code of residual pixel i (frames kept as references): background or not, then the
// error against R_I's depth estimate, the neighbours' median or the last code. False if a
// decoded code is out of range.
template <class C>
bool code_residual_depth(C& c, ResidualModels& m, ResidualFrame& f, uint32_t i,
                         ResidualNeighbours& nb, uint16_t td, int* last_depth, bool* corrupt) {
  const int bctx =
      std::min(3, nb.bg_neighbours > 0 ? 1 + (nb.nd == 0) + (nb.bg_neighbours > 4) : 0);
  if (c.bit(m.depth_background[bctx], td == 0 ? 1 : 0)) {
    (*f.depth_code)[i] = 0;
    return true;
  }
  const int has_est = (*f.has_estimate)[i] ? 1 : 0;
  int pred;
  int act = 0;
  if (has_est && (*f.estimate_depth_code)[i] != 0) {
    pred = (*f.estimate_depth_code)[i];
  } else if (nb.nd > 0) {
    const int dmax = *std::max_element(nb.depth_neighbours, nb.depth_neighbours + nb.nd);
    const int dmin = *std::min_element(nb.depth_neighbours, nb.depth_neighbours + nb.nd);
    act = dmax - dmin;
    pred = median_of(nb.depth_neighbours, nb.nd);
  } else {
    pred = *last_depth;
  }
  const int e = code_signed(c, m.depth[has_est][depth_activity_bucket(act)],
                            static_cast<int>(td) - pred, corrupt);
  const int v = pred + e;
  if (v < 1 || v > static_cast<int>(f.max_depth_code)) return false;
  (*f.depth_code)[i] = static_cast<uint16_t>(v);
  *last_depth = v;
  return true;
}

// Codes (encoder: `true_color` and `true_depth` hold the true colors/depths of the residual
// pixels, in order) or decodes into f.color / f.depth_code. `pixels` are the possible-hit
// indices in scan order. Colors are within +-near of the truth (section 5.5); f.color holds
// the reconstruction on both sides. Depth codes are exact.
template <class C>
bool code_residual(C& c, ResidualFrame& f, const std::vector<uint32_t>& pixels,
                   const std::vector<Rgb8>& true_color, const std::vector<uint16_t>& true_depth,
                   int near = 0) {
  auto models = std::make_unique<ResidualModels>();
  ResidualModels& m = *models;
  const NearQuantizer nq(near);
  bool corrupt = false;
  const uint32_t w = static_cast<uint32_t>(f.width);
  Rgb8 last = f.background;
  int last_depth = 32768;
  int last_copied = 0;
  for (size_t k = 0; k < pixels.size(); ++k) {
    const uint32_t i = pixels[k];
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    ResidualNeighbours nb = residual_neighbours(f, x, y);
    const Rgb8 t = k < true_color.size() ? true_color[k] : Rgb8{};
    Rgb8 out;
    const bool copied = code_copy(c, m, nb, last_copied, t, near, &out);
    // The prediction sorts the neighbour lists (median_of), after the palette has used them.
    const ColorPrediction p = predict_residual_color(f, i, x, y, nb, last);
    if (!copied) out = code_color_error(c, m, nq, p, t, &corrupt);
    last_copied = copied ? 1 : 0;
    (*f.color)[i] = out;
    last = out;
    if (f.depth_code) {
      const uint16_t td = k < true_depth.size() ? true_depth[k] : 0;
      if (!code_residual_depth(c, m, f, i, nb, td, &last_depth, &corrupt)) return false;
    }
    (*f.known)[i] = 1;
    if (corrupt) return false;
  }
  return !corrupt;
}

}  // namespace ibrac
