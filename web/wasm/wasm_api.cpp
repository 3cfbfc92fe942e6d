// The WebAssembly face of the decoder: a handful of extern "C" functions over ibrac::Decoder that
// web/decoder.js wraps for the page and the node tests. The decoder itself is the project's
// own (src/decoder), compiled unchanged, so the browser derives the same pixels as the server.
//
// Memory protocol: JavaScript asks for an input buffer of n bytes (ibrac_input), copies a
// message into it, then calls ibrac_set_header or ibrac_decode with the same n. Results stay
// valid until the next call on the same decoder: the decoded frame as RGBA (alpha 255, ready
// for ImageData), its number, type, camera and FNV-1a hash (base/hash.h), or a one-line error.
// Calls return an ibrac::StatusCode value, 0 on success; ibrac_status_code_name() names each
// number, so JavaScript compares codes by name (web/decoder.js), never by number or message.
//
// The video transports (docs/video-stream.md) use the same handle: ibrac_video_set_header takes
// an "IBRV" header, ibrac_video_message one binary message of records (checked, split, the
// `exact` and `preview depth` ones decoded; the `video` packet's place is returned for
// WebCodecs), ibrac_video_picture the RGBA of a decoded picture that came with depth. The
// preview then warps the preview reference: that picture with its depth, or the last exact
// frame.
#include <emscripten/emscripten.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/check.h"
#include "base/hash.h"
#include "base/orbit_view.h"
#include "decoder/decoder.h"
#include "decoder/quick_preview.h"
#include "decoder/record_framing.h"
#include "decoder/row_pool.h"
#include "decoder/video_stream.h"

namespace {

constexpr int kVideoQuickScale = 4;

ibrac::DecoderOptions one_thread() {
  ibrac::DecoderOptions o;
  o.threads = 1;
  return o;
}

struct WasmDecoder {
  // R_I's threads (ibrac_set_threads; the build with WebAssembly threads only): null, one.
  std::unique_ptr<ibrac::RowPool> pool;
  ibrac::Decoder decoder{one_thread()};
  std::vector<uint8_t> input;
  uint64_t offset = 0;  // stream position of the next record, for error messages
  ibrac::DecodedFrame frame;
  std::vector<uint8_t> rgba;
  std::string hash;
  std::string error;
  // Video transports.
  std::optional<ibrac::VideoSequenceHeader> video;
  double video_tolerance = 0.05;
  std::optional<ibrac::Reference> preview_reference;
  // The preview reference reduced kVideoQuickScale times, for ibrac_quick_preview: the video
  // transports' previews are quick ones too (the page's thread, a few milliseconds).
  std::optional<ibrac::Reference> video_quick;
  int video_kind = 0;  // of the last message: 1 exact, 3 video
  bool video_key = false;
  bool video_has_depth = false;
  uint32_t payload_offset = 0, payload_size = 0;
  struct PendingDepth {
    uint32_t frame_number = 0;
    ibrac::Camera camera;
    std::vector<uint16_t> codes;
  };
  std::optional<PendingDepth> pending_depth;  // waits for its picture (ibrac_video_picture)
  // Quick previews (decoder/quick_preview.h). The decoding side reduces the references it
  // stores (`reduced`); the page's side holds them by slot (`quick`, `quick_scale`) and warps
  // the nearest (`quick_image`, returned in `rgba`).
  ibrac::Reference reduced;
  std::vector<std::optional<ibrac::Reference>> quick;
  int quick_scale = 0;
  ibrac::ColorImage quick_image;
  // The camera of the last ibrac_orbit_camera or ibrac_predict (base/orbit_view.h).
  ibrac::Camera view_camera;
};

static_assert(sizeof(ibrac::Rgb8) == 3, "reduced colours are handed over as packed RGB");

ibrac::DecoderOptions decoder_options(const WasmDecoder& d) {
  ibrac::DecoderOptions o = one_thread();
  if (d.pool) o.runner = d.pool->runner();
  return o;
}

ibrac::RowRunner rows_of(const WasmDecoder& d) {
  return d.pool ? ibrac::RowRunner(d.pool->runner()) : ibrac::RowRunner(1);
}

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

// A camera from JavaScript's 13 numbers (position, right, up, forward, focal), checked.
ibrac::Status camera_from(const double (&numbers)[13], int width, int height, const char* what,
                          ibrac::Camera* out) {
  for (double v : numbers)
    if (!std::isfinite(v))
      return ibrac::invalid_argument(std::string(what) + " camera has a non-finite number");
  if (!(numbers[12] > 0))
    return ibrac::invalid_argument(std::string(what) + " camera focal must be positive");
  out->width = width;
  out->height = height;
  out->position = {numbers[0], numbers[1], numbers[2]};
  out->right = {numbers[3], numbers[4], numbers[5]};
  out->up = {numbers[6], numbers[7], numbers[8]};
  out->forward = {numbers[9], numbers[10], numbers[11]};
  out->focal = numbers[12];
  return ibrac::Status::Ok();
}

// The full-size camera of a quick reference or preview: the stream's header must have come.
ibrac::Status quick_camera(const WasmDecoder& d, const double (&numbers)[13], const char* what,
                           ibrac::Camera* out) {
  if (!d.decoder.has_header())
    return ibrac::invalid_argument(std::string(what) + " before the sequence header");
  const ibrac::SequenceHeader& h = d.decoder.header();
  return camera_from(numbers, h.width, h.height, what, out);
}

ibrac::WalkParams video_walk_params(const WasmDecoder& d) {
  const ibrac::VideoSequenceHeader& v = *d.video;
  return ibrac::WalkParams{v.bounds, d.video_tolerance, v.background, v.depth_bits};
}

// A preview reference from colour and depth codes (the stream's mapping). Background pixels
// of a lossy picture are not exactly the background colour; where the depth says nothing is
// there and the colour is within a few levels of it, they are taken as background, so that
// R_I does not mistake codec noise for translucent matter.
void set_preview_reference(WasmDecoder* d, const ibrac::Camera& camera, ibrac::ColorImage color,
                           std::vector<uint16_t> codes, uint32_t frame_number) {
  const ibrac::VideoSequenceHeader& v = *d->video;
  IBRAC_CHECK(codes.size() == color.pixels.size());
  constexpr int kBackgroundSlack = 8;
  for (size_t i = 0; i < codes.size(); ++i) {
    ibrac::Rgb8& c = color.pixels[i];
    const ibrac::Rgb8& bg = v.background;
    if (codes[i] == 0 && std::abs(c.r - bg.r) <= kBackgroundSlack &&
        std::abs(c.g - bg.g) <= kBackgroundSlack && std::abs(c.b - bg.b) <= kBackgroundSlack)
      c = bg;
  }
  ibrac::Reference ref;
  ref.frame_number = frame_number;
  ref.camera = camera;
  ref.camera.width = v.width;
  ref.camera.height = v.height;
  ref.color = std::move(color);
  ref.depth_code = std::move(codes);
  ibrac::finish_reference(v.bounds, v.background, v.depth_bits, &ref);
  ibrac::Reference quick;
  ibrac::reduce_reference(ref, kVideoQuickScale, video_walk_params(*d), &quick);
  d->video_quick = std::move(quick);
  d->preview_reference = std::move(ref);
}

// One binary message of a video stream: [preview depth] video, or exact (protocol.md 3.3).
ibrac::Status video_message(WasmDecoder* d, uint32_t n) {
  const ibrac::VideoSequenceHeader& v = *d->video;
  const uint8_t* base = d->input.data();
  d->video_kind = 0;
  d->video_key = false;
  d->video_has_depth = false;
  std::optional<WasmDecoder::PendingDepth> depth;
  uint32_t pos = 0;
  while (pos < n) {
    const uint64_t at = d->offset + pos;
    if (d->video_kind != 0)
      return ibrac::corrupt("record at byte " + std::to_string(at) +
                            " follows the frame's video or exact record");
    ibrac::VideoRecord rec;
    size_t size = 0;
    IBRAC_RETURN_IF_ERROR(ibrac::read_video_record({base + pos, n - pos}, at, v, &rec, &size));
    const std::string where =
        "frame " + std::to_string(rec.frame_number) + " at byte " + std::to_string(at);
    switch (rec.type) {
      case ibrac::VideoRecordType::kPreviewDepth: {
        if (depth) return ibrac::corrupt(where + ": a second preview depth record");
        WasmDecoder::PendingDepth p;
        p.frame_number = rec.frame_number;
        p.camera = rec.camera;
        IBRAC_RETURN_IF_ERROR(
            ibrac::decode_preview_depth(v, rec.depth_format, rec.payload, where, &p.codes));
        depth = std::move(p);
        break;
      }
      case ibrac::VideoRecordType::kVideo:
        if (depth && depth->frame_number != rec.frame_number)
          return ibrac::corrupt(where + ": the preview depth before it is for frame " +
                                std::to_string(depth->frame_number));
        d->video_kind = 3;
        d->video_key = rec.key;
        d->payload_offset = static_cast<uint32_t>(rec.payload.data() - base);
        d->payload_size = static_cast<uint32_t>(rec.payload.size());
        break;
      case ibrac::VideoRecordType::kExact: {
        if (depth) return ibrac::corrupt(where + ": an exact record after a preview depth");
        ibrac::ColorImage color;
        std::vector<uint16_t> codes;
        IBRAC_RETURN_IF_ERROR(ibrac::decode_exact_frame(v, rec.payload, where, &color, &codes));
        to_rgba(color, &d->rgba);
        d->hash = ibrac::hex64(ibrac::frame_hash(color));
        set_preview_reference(d, rec.camera, std::move(color), std::move(codes), rec.frame_number);
        d->video_kind = 1;
        break;
      }
    }
    d->frame.frame_number = rec.frame_number;
    // A `video` record has no camera (video-stream.md 4.1): the last camera read stays, which
    // is its preview depth's when it came with one.
    if (rec.type != ibrac::VideoRecordType::kVideo) d->frame.camera = rec.camera;
    pos += static_cast<uint32_t>(size);
  }
  if (d->video_kind == 0)
    return ibrac::corrupt("message at byte " + std::to_string(d->offset) +
                          " has no video or exact record");
  d->video_has_depth = depth.has_value();
  if (depth) d->pending_depth = std::move(depth);
  return ibrac::Status::Ok();
}

// A camera's 13 numbers: 0-2 position, 3-5 right, 6-8 up, 9-11 forward, 12 focal; 0 beyond.
double camera_number(const ibrac::Camera& c, int i) {
  const ibrac::Vec3* v[4] = {&c.position, &c.right, &c.up, &c.forward};
  if (i >= 0 && i < 12) {
    const ibrac::Vec3& e = *v[i / 3];
    return i % 3 == 0 ? e.x : i % 3 == 1 ? e.y : e.z;
  }
  return i == 12 ? c.focal : 0.0;
}

}  // namespace

extern "C" {

// The name of status code `code` ("ok", "corrupt", ...; base/status.h), or "" past the last.
EMSCRIPTEN_KEEPALIVE const char* ibrac_status_code_name(int code) {
  if (code < 0 || code >= ibrac::kStatusCodeCount) return "";
  return ibrac::status_code_name(static_cast<ibrac::StatusCode>(code));
}

EMSCRIPTEN_KEEPALIVE WasmDecoder* ibrac_create() {
  return new WasmDecoder();
}

EMSCRIPTEN_KEEPALIVE void ibrac_destroy(WasmDecoder* d) {
  delete d;
}

// R_I on `threads` threads from now on (the calling one included), in the build with
// WebAssembly threads (ibrac_decoder_mt); the plain build stays on one. Starts a new stream:
// the header and every reference are dropped, so call it before the header. Returns the
// number of threads R_I now uses. The emscripten module must have been started with at least
// threads - 1 pool Workers (the factory's `ibracWorkers`, web/decoder.js).
EMSCRIPTEN_KEEPALIVE int ibrac_set_threads(WasmDecoder* d, int threads) {
#ifdef __EMSCRIPTEN_PTHREADS__
  constexpr int kMaxThreads = 16;
  threads = threads < 1 ? 1 : threads > kMaxThreads ? kMaxThreads : threads;
#else
  threads = 1;
#endif
  d->decoder = ibrac::Decoder{one_thread()};  // before the pool it may run on goes
  d->pool.reset();
  if (threads > 1) d->pool = std::make_unique<ibrac::RowPool>(threads);
  d->decoder = ibrac::Decoder{decoder_options(*d)};
  d->video.reset();
  d->preview_reference.reset();
  d->video_quick.reset();
  d->pending_depth.reset();
  d->quick.clear();
  d->frame = {};
  return threads;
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
  d->video.reset();
  d->preview_reference.reset();
  d->video_quick.reset();
  d->pending_depth.reset();
  const ibrac::Status s = d->decoder.set_sequence_header({d->input.data(), n});
  if (!s.ok()) return fail(d, s.with_context("sequence header"));
  d->quick.assign(static_cast<size_t>(d->decoder.header().max_references), std::nullopt);
  d->quick_scale = 0;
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

// A video stream's header; `tolerance` is R_I's for previews (the stream message's).
EMSCRIPTEN_KEEPALIVE int ibrac_video_set_header(WasmDecoder* d, uint32_t n, double tolerance) {
  if (n > d->input.size())
    return fail(d, ibrac::invalid_argument("header larger than the input buffer"));
  d->error.clear();
  d->decoder = ibrac::Decoder{decoder_options(*d)};
  d->video.reset();
  d->preview_reference.reset();
  d->video_quick.reset();
  d->pending_depth.reset();
  d->frame = {};
  ibrac::VideoSequenceHeader h;
  const ibrac::Status s = ibrac::parse_video_sequence_header({d->input.data(), n}, &h);
  if (!s.ok()) return fail(d, s.with_context("video sequence header"));
  const uint64_t pixels = static_cast<uint64_t>(h.width) * static_cast<uint64_t>(h.height);
  if (pixels > ibrac::kDefaultMaxDecodePixels)
    return fail(d, ibrac::limit_exceeded("video sequence header: " + std::to_string(h.width) + "x" +
                                         std::to_string(h.height) +
                                         " is more pixels than this decoder holds"));
  if (!(tolerance > 0 && tolerance <= 1)) tolerance = 0.05;
  d->video = h;
  d->video_tolerance = tolerance;
  d->offset = n;
  return 0;
}

EMSCRIPTEN_KEEPALIVE int ibrac_video_message(WasmDecoder* d, uint32_t n) {
  if (n > d->input.size())
    return fail(d, ibrac::invalid_argument("message larger than the input buffer"));
  d->error.clear();
  if (!d->video) return fail(d, ibrac::invalid_argument("video message before the header"));
  const ibrac::Status s = video_message(d, n);
  d->offset += n;
  if (!s.ok()) {
    d->video_kind = 0;
    return fail(d, s);
  }
  return 0;
}

// The decoded picture (RGBA, width x height, in the input buffer) of `frame`: with the depth
// that came with it, the new preview reference.
EMSCRIPTEN_KEEPALIVE int ibrac_video_picture(WasmDecoder* d, uint32_t frame, uint32_t n) {
  d->error.clear();
  if (!d->video) return fail(d, ibrac::invalid_argument("picture before the header"));
  const ibrac::VideoSequenceHeader& v = *d->video;
  const uint64_t want = static_cast<uint64_t>(v.width) * v.height * 4;
  if (n != want || n > d->input.size())
    return fail(d, ibrac::invalid_argument("picture of " + std::to_string(n) + " bytes, want " +
                                           std::to_string(want)));
  if (!d->pending_depth || d->pending_depth->frame_number != frame)
    return fail(d, ibrac::invalid_argument("picture of frame " + std::to_string(frame) +
                                           " came with no preview depth"));
  ibrac::ColorImage color(v.width, v.height);
  const uint8_t* p = d->input.data();
  for (ibrac::Rgb8& c : color.pixels) {
    c = {p[0], p[1], p[2]};
    p += 4;
  }
  WasmDecoder::PendingDepth depth = std::move(*d->pending_depth);
  d->pending_depth.reset();
  set_preview_reference(d, depth.camera, std::move(color), std::move(depth.codes), frame);
  return 0;
}

EMSCRIPTEN_KEEPALIVE int ibrac_video_kind(WasmDecoder* d) {
  return d->video_kind;
}
EMSCRIPTEN_KEEPALIVE int ibrac_video_key(WasmDecoder* d) {
  return d->video_key ? 1 : 0;
}
EMSCRIPTEN_KEEPALIVE int ibrac_video_has_depth(WasmDecoder* d) {
  return d->video_has_depth ? 1 : 0;
}
EMSCRIPTEN_KEEPALIVE uint8_t* ibrac_video_payload(WasmDecoder* d) {
  return d->input.data() + d->payload_offset;
}
EMSCRIPTEN_KEEPALIVE uint32_t ibrac_video_payload_size(WasmDecoder* d) {
  return d->payload_size;
}

// The immediate estimate for a camera (Decoder::preview), given as the 13 numbers of
// base/camera.h; the result replaces the RGBA buffer (the frame's hash stays that of the last
// decoded frame).
EMSCRIPTEN_KEEPALIVE int ibrac_preview(WasmDecoder* d, double px, double py, double pz, double rx,
                                       double ry, double rz, double ux, double uy, double uz,
                                       double fx, double fy, double fz, double focal) {
  d->error.clear();
  if (!d->decoder.has_header() && !d->video)
    return fail(d, ibrac::invalid_argument("preview before the sequence header"));
  const double numbers[13] = {px, py, pz, rx, ry, rz, ux, uy, uz, fx, fy, fz, focal};
  ibrac::Camera c;
  if (ibrac::Status s =
          camera_from(numbers, d->video ? d->video->width : d->decoder.header().width,
                      d->video ? d->video->height : d->decoder.header().height, "preview", &c);
      !s.ok())
    return fail(d, s);
  ibrac::ColorImage img;
  ibrac::Status s = ibrac::Status::Ok();
  if (d->video) {
    if (!d->preview_reference)
      return fail(d, ibrac::invalid_argument("preview before the first preview reference"));
    const ibrac::VideoSequenceHeader& v = *d->video;
    const ibrac::WalkParams params{v.bounds, d->video_tolerance, v.background, v.depth_bits};
    s = ibrac::preview_from_reference(*d->preview_reference, params, c, rows_of(*d), &img);
  } else {
    s = d->decoder.preview(c, &img);
  }
  if (!s.ok()) return fail(d, s);
  to_rgba(img, &d->rgba);
  return 0;
}

EMSCRIPTEN_KEEPALIVE const char* ibrac_error(WasmDecoder* d) {
  return d->error.c_str();
}
EMSCRIPTEN_KEEPALIVE int ibrac_width(WasmDecoder* d) {
  if (d->video) return d->video->width;
  return d->decoder.has_header() ? d->decoder.header().width : 0;
}
EMSCRIPTEN_KEEPALIVE int ibrac_height(WasmDecoder* d) {
  if (d->video) return d->video->height;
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
// 1 for a hidden frame (docs/bitstream.md 3.4): stored as a reference, never displayed.
EMSCRIPTEN_KEEPALIVE int ibrac_frame_hidden(WasmDecoder* d) {
  return d->frame.hidden ? 1 : 0;
}
EMSCRIPTEN_KEEPALIVE int ibrac_frame_type(WasmDecoder* d) {
  return static_cast<int>(d->frame.type);
}
EMSCRIPTEN_KEEPALIVE uint32_t ibrac_residual_pixels(WasmDecoder* d) {
  return d->frame.residual_pixels;
}

// The slot the last decoded frame was stored in, -1 if none.
EMSCRIPTEN_KEEPALIVE int ibrac_frame_stored_slot(WasmDecoder* d) {
  return d->frame.stored_slot;
}

// Quick previews, the decoding side: the reference in `slot` reduced `scale` times
// (reduce_reference), then ibrac_reduced_width/height/rgb/codes until the next call.
EMSCRIPTEN_KEEPALIVE int ibrac_reduce(WasmDecoder* d, int slot, int scale) {
  d->error.clear();
  if (!d->decoder.has_header())
    return fail(d, ibrac::invalid_argument("reduce before the sequence header"));
  const ibrac::Reference* ref = d->decoder.reference(slot);
  if (!ref)
    return fail(
        d, ibrac::invalid_argument("reduce: slot " + std::to_string(slot) + " holds no reference"));
  if (scale < 1 || scale > 64)
    return fail(d, ibrac::invalid_argument("reduce: scale must be 1..64"));
  ibrac::reduce_reference(*ref, scale, ibrac::walk_params_of(d->decoder.header()), &d->reduced);
  return 0;
}
EMSCRIPTEN_KEEPALIVE int ibrac_reduced_width(WasmDecoder* d) {
  return d->reduced.color.width;
}
EMSCRIPTEN_KEEPALIVE int ibrac_reduced_height(WasmDecoder* d) {
  return d->reduced.color.height;
}
EMSCRIPTEN_KEEPALIVE const uint8_t* ibrac_reduced_rgb(WasmDecoder* d) {
  return reinterpret_cast<const uint8_t*>(d->reduced.color.pixels.data());
}
EMSCRIPTEN_KEEPALIVE const uint16_t* ibrac_reduced_codes(WasmDecoder* d) {
  return d->reduced.depth_code.data();
}

// Quick previews, the page's side: the input buffer holds a reduced reference of `slot`
// (packed RGB, then the depth codes as 16-bit little-endian; the reduced size of the stream's
// at `scale`), whose full-size camera is the 13 numbers. Every quick reference has the same scale:
// a new scale drops the others.
EMSCRIPTEN_KEEPALIVE int ibrac_quick_reference(WasmDecoder* d, int slot, int scale, uint32_t n,
                                               double px, double py, double pz, double rx,
                                               double ry, double rz, double ux, double uy,
                                               double uz, double fx, double fy, double fz,
                                               double focal) {
  d->error.clear();
  const double numbers[13] = {px, py, pz, rx, ry, rz, ux, uy, uz, fx, fy, fz, focal};
  ibrac::Camera full;
  if (ibrac::Status s = quick_camera(*d, numbers, "quick reference", &full); !s.ok())
    return fail(d, s);
  if (slot < 0 || static_cast<size_t>(slot) >= d->quick.size())
    return fail(d, ibrac::invalid_argument("quick reference: no slot " + std::to_string(slot)));
  if (scale < 1 || scale > 64)
    return fail(d, ibrac::invalid_argument("quick reference: scale must be 1..64"));
  const ibrac::SequenceHeader& h = d->decoder.header();
  ibrac::Reference ref;
  ref.camera = ibrac::reduced_camera(full, scale);
  const size_t pixels = static_cast<size_t>(ref.camera.width) * ref.camera.height;
  if (n != pixels * 5 || n > d->input.size())
    return fail(d, ibrac::invalid_argument("quick reference of " + std::to_string(n) +
                                           " bytes, want " + std::to_string(pixels * 5)));
  ref.color.width = ref.camera.width;
  ref.color.height = ref.camera.height;
  ref.color.pixels.resize(pixels);
  ref.depth_code.resize(pixels);
  std::memcpy(ref.color.pixels.data(), d->input.data(), pixels * 3);
  const uint8_t* codes = d->input.data() + pixels * 3;
  const uint32_t max_code = (1u << h.depth_bits) - 1u;
  for (size_t i = 0; i < pixels; ++i) {
    const uint32_t c = codes[2 * i] | (static_cast<uint32_t>(codes[2 * i + 1]) << 8);
    if (c > max_code)
      return fail(d, ibrac::invalid_argument("quick reference: depth code " + std::to_string(c) +
                                             " at pixel " + std::to_string(i) + " beyond " +
                                             std::to_string(max_code)));
    ref.depth_code[i] = static_cast<uint16_t>(c);
  }
  ibrac::finish_reference(h.bounds, h.background, h.depth_bits, &ref);
  if (scale != d->quick_scale)
    for (std::optional<ibrac::Reference>& q : d->quick) q.reset();
  d->quick_scale = scale;
  d->quick[static_cast<size_t>(slot)] = std::move(ref);
  return 0;
}

// The quick preview of a full-size camera (13 numbers) from the nearest quick reference; the
// reduced image replaces the RGBA buffer, ibrac_quick_width/height give its size.
EMSCRIPTEN_KEEPALIVE int ibrac_quick_preview(WasmDecoder* d, double px, double py, double pz,
                                             double rx, double ry, double rz, double ux, double uy,
                                             double uz, double fx, double fy, double fz,
                                             double focal) {
  d->error.clear();
  const double numbers[13] = {px, py, pz, rx, ry, rz, ux, uy, uz, fx, fy, fz, focal};
  ibrac::Camera c;
  if (d->video) {
    // A video stream: from its preview reference, reduced (the last picture that came with
    // depth, or the last exact frame).
    const ibrac::VideoSequenceHeader& v = *d->video;
    if (ibrac::Status s = camera_from(numbers, v.width, v.height, "quick preview", &c); !s.ok())
      return fail(d, s);
    if (!d->video_quick)
      return fail(d, ibrac::invalid_argument("quick preview before the first preview reference"));
    const ibrac::Status s = ibrac::quick_preview(*d->video_quick, kVideoQuickScale,
                                                 video_walk_params(*d), c, &d->quick_image);
    if (!s.ok()) return fail(d, s);
    to_rgba(d->quick_image, &d->rgba);
    return 0;
  }
  if (ibrac::Status s = quick_camera(*d, numbers, "quick preview", &c); !s.ok()) return fail(d, s);
  const ibrac::SequenceHeader& h = d->decoder.header();
  std::vector<const ibrac::Camera*> cameras;
  for (const std::optional<ibrac::Reference>& q : d->quick)
    cameras.push_back(q ? &q->camera : nullptr);
  const ibrac::Vec3 center = (h.bounds.lo + h.bounds.hi) * 0.5;
  const int k = ibrac::nearest_camera(cameras, c, center);
  if (k < 0) return fail(d, ibrac::invalid_argument("quick preview before the first reference"));
  const ibrac::Status s = ibrac::quick_preview(*d->quick[static_cast<size_t>(k)], d->quick_scale,
                                               ibrac::walk_params_of(h), c, &d->quick_image);
  if (!s.ok()) return fail(d, s);
  to_rgba(d->quick_image, &d->rgba);
  return 0;
}
EMSCRIPTEN_KEEPALIVE int ibrac_quick_width(WasmDecoder* d) {
  return d->quick_image.width;
}
EMSCRIPTEN_KEEPALIVE int ibrac_quick_height(WasmDecoder* d) {
  return d->quick_image.height;
}

// The camera of an orbit view (docs/protocol.md 4.2) as the server computes it, bit for bit
// (base/orbit_view.h): read it with ibrac_view_camera. Returns kInvalidArgument for a size
// outside 1..8192 or a camera no record could carry.
EMSCRIPTEN_KEEPALIVE int ibrac_orbit_camera(WasmDecoder* d, double azimuth, double elevation,
                                            double distance, double tx, double ty, double tz,
                                            double fov, int width, int height) {
  d->error.clear();
  if (width < 1 || width > 8192 || height < 1 || height > 8192)
    return fail(d, ibrac::invalid_argument("orbit camera: size outside 1..8192"));
  d->view_camera =
      ibrac::orbit_view_camera(azimuth, elevation, distance, {tx, ty, tz}, fov, width, height);
  if (!ibrac::framing::stream_camera_valid(d->view_camera))
    return fail(d, ibrac::invalid_argument("orbit camera: the view gives no valid camera"));
  return 0;
}

// Issue 10: R_I for an orbit view now, before the server's frame for it arrives
// (Decoder::predict against the references the server will most likely name; `max_angle`:
// the stream message's). The camera is the server's for that view (ibrac_orbit_camera, also
// left in ibrac_view_camera); the frame whose record carries it and names those references
// then decodes without walking them. Returns kOk, or kInvalidArgument before an IBRAC
// sequence header or for a view that gives no valid camera.
EMSCRIPTEN_KEEPALIVE int ibrac_predict(WasmDecoder* d, double azimuth, double elevation,
                                       double distance, double tx, double ty, double tz, double fov,
                                       double max_angle) {
  d->error.clear();
  if (!d->decoder.has_header() || d->video)
    return fail(d, ibrac::invalid_argument("predict before an IBRAC sequence header"));
  const ibrac::SequenceHeader& h = d->decoder.header();
  d->view_camera =
      ibrac::orbit_view_camera(azimuth, elevation, distance, {tx, ty, tz}, fov, h.width, h.height);
  const ibrac::Status s = d->decoder.predict(d->view_camera, max_angle);
  if (!s.ok()) return fail(d, s);
  return 0;
}

// ibrac_predict for a camera given as its 13 numbers (as ibrac_preview takes them).
EMSCRIPTEN_KEEPALIVE int ibrac_predict_camera(WasmDecoder* d, double px, double py, double pz,
                                              double rx, double ry, double rz, double ux, double uy,
                                              double uz, double fx, double fy, double fz,
                                              double focal, double max_angle) {
  d->error.clear();
  if (!d->decoder.has_header() || d->video)
    return fail(d, ibrac::invalid_argument("predict before an IBRAC sequence header"));
  const double numbers[13] = {px, py, pz, rx, ry, rz, ux, uy, uz, fx, fy, fz, focal};
  ibrac::Camera c;
  if (ibrac::Status s = quick_camera(*d, numbers, "predict", &c); !s.ok()) return fail(d, s);
  const ibrac::Status s = d->decoder.predict(c, max_angle);
  if (!s.ok()) return fail(d, s);
  return 0;
}

// How many walks ibrac_predict has run since the decoder was made (Decoder::walks_run_ahead).
EMSCRIPTEN_KEEPALIVE double ibrac_walks_run_ahead(WasmDecoder* d) {
  return static_cast<double>(d->decoder.walks_run_ahead());
}

// How many of the last decoded P-frame's references had their walk run ahead by ibrac_predict.
EMSCRIPTEN_KEEPALIVE int ibrac_frame_predicted_walks(WasmDecoder* d) {
  return d->frame.predicted_walks;
}

// The camera of the last ibrac_orbit_camera or ibrac_predict, numbered as ibrac_frame_camera.
EMSCRIPTEN_KEEPALIVE double ibrac_view_camera(WasmDecoder* d, int i) {
  return camera_number(d->view_camera, i);
}

// Camera of the last decoded frame: 0-2 position, 3-5 right, 6-8 up, 9-11 forward, 12 focal.
EMSCRIPTEN_KEEPALIVE double ibrac_frame_camera(WasmDecoder* d, int i) {
  return camera_number(d->frame.camera, i);
}

}  // extern "C"
