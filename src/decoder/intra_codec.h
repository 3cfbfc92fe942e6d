// The I-frame model (bitstream.md section 5.3): a reference image's depth codes and RGB8 color,
// coded without loss in scan order. Depth first per pixel (a background flag, then a MED
// prediction error over non-background neighbours), then green with MED and red and blue
// predicted by MED plus green's error (inter-channel decorrelation), each error in a context of
// local activity. Written once for both directions (range_coder.h).
#pragma once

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

// The depth half of the model: what code_depth() uses alone and code_intra() per pixel.
struct DepthModels {
  Prob background[3];
  SignedModel depth[kActivityBuckets];
};

struct IntraModels {
  DepthModels depth;
  SignedModel green[2][kActivityBuckets];
  SignedModel red[2][kActivityBuckets][3];
  SignedModel blue[2][kActivityBuckets][3];
};

// One pixel's depth code (section 5.3, "Depth"): a background bit, then for a non-background
// pixel the error against MED(W, N, NW) or the nearest non-zero neighbour or `*last_depth`.
// Returns false when the decoder met an impossible value.
template <class C>
bool code_depth_pixel(C& c, DepthModels& m, int x, int y, int width, uint32_t max_code,
                      uint16_t* depth, int* last_depth, bool* corrupt) {
  const size_t i = static_cast<size_t>(y) * width + x;
  const bool has_w = x > 0, has_n = y > 0, has_nw = x > 0 && y > 0;
  const uint16_t dw = has_w ? depth[i - 1] : 0, dn = has_n ? depth[i - width] : 0;
  const uint16_t dnw = has_nw ? depth[i - width - 1] : 0;
  const int bg_ctx = (has_w && dw == 0) + (has_n && dn == 0);
  const int is_bg = c.bit(m.background[bg_ctx], depth[i] == 0 ? 1 : 0);
  if (is_bg) {
    depth[i] = 0;
    return true;
  }
  int pred;
  int act = 0;
  if (dw && dn && dnw) {
    pred = med_predict(dw, dn, dnw);
    act = std::abs(dw - dnw) + std::abs(dn - dnw);
  } else if (dw) {
    pred = dw;
  } else if (dn) {
    pred = dn;
  } else {
    pred = *last_depth;
  }
  const int e = code_signed(c, m.depth[depth_activity_bucket(act)],
                            static_cast<int>(depth[i]) - pred, corrupt);
  const int v = pred + e;
  if (v < 1 || v > static_cast<int>(max_code)) return false;
  depth[i] = static_cast<uint16_t>(v);
  *last_depth = v;
  return true;
}

// Codes (encoder) or fills (decoder) `depth` and `color`, both width * height. Colors pass the
// near-lossless quantizer (section 5.5) with `near`, except where the depth code is 0: there
// the color is exact, so that a background pixel stays the background and a translucent one
// stays translucent (R_I's classes depend on both, 6.4). The encoder's `color` holds the
// reconstruction afterwards, which is what both sides keep as the reference. Returns false when
// the decoder met an impossible value (the payload is corrupt).
template <class C>
bool code_intra(C& c, int width, int height, uint32_t max_code, uint16_t* depth, Rgb8* color,
                int near = 0) {
  auto models = std::make_unique<IntraModels>();
  IntraModels& m = *models;
  const NearQuantizer lossless(0), quantizer(near);
  bool corrupt = false;
  int last_depth = 32768;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const bool has_w = x > 0, has_n = y > 0, has_nw = x > 0 && y > 0;
      const bool has_ne = y > 0 && x + 1 < width;
      if (!code_depth_pixel(c, m.depth, x, y, width, max_code, depth, &last_depth, &corrupt))
        return false;
      // Color.
      const Rgb8 cw = has_w ? color[i - 1] : Rgb8{};
      const Rgb8 cn = has_n ? color[i - width] : cw;
      const Rgb8 cnw = has_nw ? color[i - width - 1] : cn;
      const Rgb8 cne = has_ne ? color[i - width + 1] : cn;
      const Rgb8 wv = has_w ? cw : cn;
      const int act = std::abs(wv.g - cnw.g) + std::abs(cn.g - cnw.g) + std::abs(cne.g - cn.g);
      const int a = activity_bucket(act);
      const int bgc = depth[i] == 0 ? 1 : 0;
      const ChannelPrediction p{med_predict(wv.r, cn.r, cnw.r), med_predict(wv.g, cn.g, cnw.g),
                                med_predict(wv.b, cn.b, cnw.b)};
      color[i] = code_color(c, bgc ? lossless : quantizer, m.green[bgc][a], m.red[bgc][a],
                            m.blue[bgc][a], p, color[i], &corrupt);
      if (corrupt) return false;
    }
  }
  return !corrupt;
}

// The depth codes alone, with the depth half of the intra model and the same contexts
// (docs/video-stream.md, the preview depth record): a video stream's client gets the colour
// from its decoded picture and only the depth from this. Returns false on a corrupt payload.
template <class C>
bool code_depth(C& c, int width, int height, uint32_t max_code, uint16_t* depth) {
  DepthModels m;
  bool corrupt = false;
  int last_depth = 32768;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!code_depth_pixel(c, m, x, y, width, max_code, depth, &last_depth, &corrupt))
        return false;
      if (corrupt) return false;
    }
  }
  return true;
}

}  // namespace ibrac
