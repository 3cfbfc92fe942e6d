// The WebAssembly face of the decoder: a handful of extern "C" functions over ibrac::Decoder that
// web/decoder.js wraps for the page and the node tests. The decoder itself is the project's
// own (src/decoder), compiled unchanged, so the browser derives the same pixels as the server.
//
// Memory protocol: JavaScript asks for an input buffer of n bytes (ibrac_input), copies a
// message into it, then calls ibrac_set_header or ibrac_decode with the same n. Results stay
// valid until the next call on the same decoder: the decoded frame as RGBA (alpha 255, ready
// for ImageData), its number, type, camera and FNV-1a hash (base/hash.h), or a one-line error.
// Status codes are ibrac::StatusCode values; 0 is success.
#include <emscripten/emscripten.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "base/hash.h"
#include "decoder/decoder.h"

namespace {

struct WasmDecoder {
  ibrac::Decoder decoder{ibrac::DecoderOptions{1}};
  std::vector<uint8_t> input;
  uint64_t offset = 0;  // stream position of the next record, for error messages
  ibrac::DecodedFrame frame;
  std::vector<uint8_t> rgba;
  std::string hash;
  std::string error;
};

void to_rgba(const ibrac::ColorImage& img, std::vector<uint8_t>* out) {
  out->resize(img.pixels.size() * 4);
  uint8_t* p = out->data();
  for (const ibrac::Rgb8& c : img.pixels) {
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
    p[3] = 255;
    p += 4;
  }
}

int fail(WasmDecoder* d, const ibrac::Status& s) {
  d->error = s.message();
  return static_cast<int>(s.code());
}

}  // namespace

extern "C" {

EMSCRIPTEN_KEEPALIVE WasmDecoder* ibrac_create() {
  return new WasmDecoder();
}

EMSCRIPTEN_KEEPALIVE void ibrac_destroy(WasmDecoder* d) {
  delete d;
}

// A buffer of at least n bytes for the next message; null if n exceeds what any frame may be.
EMSCRIPTEN_KEEPALIVE uint8_t* ibrac_input(WasmDecoder* d, uint32_t n) {
  constexpr uint32_t kMaxMessage = 1u << 30;
  if (n > kMaxMessage) return nullptr;
  if (d->input.size() < n) d->input.resize(n);
  return d->input.data();
}

EMSCRIPTEN_KEEPALIVE int ibrac_set_header(WasmDecoder* d, uint32_t n) {
  if (n > d->input.size())
    return fail(d, ibrac::invalid_argument("header larger than the input buffer"));
  d->error.clear();
  const ibrac::Status s = d->decoder.set_sequence_header({d->input.data(), n});
  if (!s.ok()) return fail(d, s.with_context("sequence header"));
  d->offset = n;
  d->frame = {};
  return 0;
}

EMSCRIPTEN_KEEPALIVE int ibrac_decode(WasmDecoder* d, uint32_t n) {
  if (n > d->input.size())
    return fail(d, ibrac::invalid_argument("record larger than the input buffer"));
  d->error.clear();
  const uint64_t offset = d->offset;
  d->offset += n;
  const ibrac::Status s = d->decoder.decode_frame({d->input.data(), n}, offset, &d->frame);
  if (!s.ok()) return fail(d, s);
  to_rgba(d->frame.color, &d->rgba);
  d->hash = ibrac::hex64(ibrac::frame_hash(d->frame.color));
  return 0;
}

// The immediate estimate for a camera (Decoder::preview), given as the 13 numbers of
// base/camera.h; the result replaces the RGBA buffer (the frame's hash stays that of the last
// decoded frame).
EMSCRIPTEN_KEEPALIVE int ibrac_preview(WasmDecoder* d, double px, double py, double pz, double rx,
                                       double ry, double rz, double ux, double uy, double uz,
                                       double fx, double fy, double fz, double focal) {
  d->error.clear();
  if (!d->decoder.has_header())
    return fail(d, ibrac::invalid_argument("preview before the sequence header"));
  const double numbers[] = {px, py, pz, rx, ry, rz, ux, uy, uz, fx, fy, fz, focal};
  for (double v : numbers)
    if (!std::isfinite(v))
      return fail(d, ibrac::invalid_argument("preview camera has a non-finite number"));
  if (!(focal > 0))
    return fail(d, ibrac::invalid_argument("preview camera focal must be positive"));
  ibrac::Camera c;
  c.width = d->decoder.header().width;
  c.height = d->decoder.header().height;
  c.position = {px, py, pz};
  c.right = {rx, ry, rz};
  c.up = {ux, uy, uz};
  c.forward = {fx, fy, fz};
  c.focal = focal;
  ibrac::ColorImage img;
  const ibrac::Status s = d->decoder.preview(c, &img);
  if (!s.ok()) return fail(d, s);
  to_rgba(img, &d->rgba);
  return 0;
}

EMSCRIPTEN_KEEPALIVE const char* ibrac_error(WasmDecoder* d) {
  return d->error.c_str();
}
EMSCRIPTEN_KEEPALIVE int ibrac_width(WasmDecoder* d) {
  return d->decoder.has_header() ? d->decoder.header().width : 0;
}
EMSCRIPTEN_KEEPALIVE int ibrac_height(WasmDecoder* d) {
  return d->decoder.has_header() ? d->decoder.header().height : 0;
}
EMSCRIPTEN_KEEPALIVE double ibrac_tolerance(WasmDecoder* d) {
  return d->decoder.has_header() ? d->decoder.header().tolerance : 0.0;
}
EMSCRIPTEN_KEEPALIVE uint8_t* ibrac_rgba(WasmDecoder* d) {
  return d->rgba.data();
}
EMSCRIPTEN_KEEPALIVE const char* ibrac_frame_hash(WasmDecoder* d) {
  return d->hash.c_str();
}
EMSCRIPTEN_KEEPALIVE uint32_t ibrac_frame_number(WasmDecoder* d) {
  return d->frame.frame_number;
}
EMSCRIPTEN_KEEPALIVE int ibrac_frame_type(WasmDecoder* d) {
  return static_cast<int>(d->frame.type);
}
EMSCRIPTEN_KEEPALIVE uint32_t ibrac_residual_pixels(WasmDecoder* d) {
  return d->frame.residual_pixels;
}

// Camera of the last decoded frame: 0-2 position, 3-5 right, 6-8 up, 9-11 forward, 12 focal.
EMSCRIPTEN_KEEPALIVE double ibrac_frame_camera(WasmDecoder* d, int i) {
  const ibrac::Camera& c = d->frame.camera;
  const ibrac::Vec3* v[4] = {&c.position, &c.right, &c.up, &c.forward};
  if (i >= 0 && i < 12) {
    const ibrac::Vec3& e = *v[i / 3];
    return i % 3 == 0 ? e.x : i % 3 == 1 ? e.y : e.z;
  }
  return i == 12 ? c.focal : 0.0;
}

}  // extern "C"
