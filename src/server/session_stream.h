// One session's stream, whatever the transport (docs/protocol.md section 2.1): the IBRAC stream
// of bitstream.md, or IBRAC-built frames through a video codec (docs/video-stream.md). The
// WebSocket session (web_server.cpp) only sends what this gives it: a sequence header, then per
// frame one binary message and the numbers of its `frame` text message.
//
// Not thread-safe: a session runs at most one job at a time on it.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/status.h"
#include "decoder/video_stream.h"
#include "encoder/encoder.h"
#include "encoder/video_stream_encoder.h"
#include "render/model_renderer.h"
#include "server/protocol.h"

namespace ibrac::server {

// `serve --crf`, `--max-bitrate`: the video encoder's rate control; `--preview-scale`,
// `--preview-spacing`: the preview depth the client gets (docs/video-stream.md 4.2).
struct VideoSettings {
  int crf = -1;             // the codec's own constant-quality scale; -1: its default
  int64_t max_bitrate = 0;  // bits per second; 0: no cap
  int preview_scale = kDefaultPreviewScale;
  double preview_spacing = kDefaultPreviewSpacing;  // degrees
};

// One frame ready for the socket: the binary message and what its text message says.
struct SessionFrame {
  std::vector<uint8_t> bytes;  // the record(s), in stream order
  FrameStats stats;            // of the IBRAC build; stats.bytes = bytes.size()
  std::string hash;            // 16 hex digits: what a client that decodes `bytes` must get
  // `hash` is empty and comes from finish_hash(), after `bytes` have gone (defer_hashes).
  bool hash_follows = false;
  FrameKind kind = FrameKind::kDerived;
  bool key = false;  // video: the packet is a key frame
  double rendered_fraction = 0;
  // Of rendered_fraction, the rows of a reference placed ahead rendered for this frame (1: the
  // whole reference; less: what the idle cores left of it, server/idle_references.h); charged
  // as a full render's pixels, the rest as the P-frame's own (render_charge.h).
  double reference_fraction = 0;
  size_t depth_bytes = 0;
  double video_encode_ms = 0;
  // IBRAC: the record is `hidden` (bitstream.md 3.4), a reference rendered in the background for
  // the P-frames after it, which the client decodes and does not show (docs/protocol.md 5.2).
  bool hidden = false;
};

class SessionStream {
 public:
  virtual ~SessionStream() = default;
  virtual Transport transport() const = 0;
  virtual std::string codec_string() const = 0;  // WebCodecs codec string; "" for ibrac
  virtual std::vector<uint8_t> sequence_header() const = 0;
  virtual Aabb bounds() const = 0;  // what the sequence header carries
  // Video: the constant quality the codec runs at (its own scale); -1 for ibrac.
  virtual int crf() const { return -1; }
  // The next frame for `camera`.
  virtual StatusOr<SessionFrame> encode(const Camera& camera) = 0;
  // The camera has rested (serve --rest-ms): a lossless full render of it, exact on the
  // client. IBRAC: an I-frame (a new reference); video: an `exact` record.
  // Gives up with StatusCode::kCancelled, the stream unchanged, once `cancel` becomes true: a
  // newer camera never waits for a rest frame's full render.
  virtual StatusOr<SessionFrame> encode_rest(const Camera& camera,
                                             const std::atomic<bool>* cancel) = 0;
  // References in the background (docs/architecture.md): the next frame for `camera` as a
  // P-frame from the current reference even when the reference policy wants a new one, which
  // it then says in `*reference_due`; a full render only when there is no reference, a key
  // frame is due, or R_I leaves more than `max_fraction` of the pixels to R_M.
  virtual StatusOr<SessionFrame> encode_deferring(const Camera& camera, double max_fraction,
                                                  bool* reference_due) = 0;
  // What render_reference() needs to render a reference for this stream on another thread.
  virtual WalkParams walk_params() const = 0;
  // Makes `reference` (rendered with walk_params()) the base of the next frames. IBRAC: returns
  // the I-frame that carries it, which must reach the client before a P-frame names it; with
  // `hidden` its record has the bitstream's `hidden` flag (3.4) and the number the reference
  // has (the displayed frame whose camera it is), else it is the next displayed frame. Video:
  // nothing to send (only the server holds references), an empty optional.
  virtual StatusOr<std::optional<SessionFrame>> adopt_reference(Reference reference,
                                                                bool hidden) = 0;
  // The next encode() starts a fresh decoding point (video: a key frame; IBRAC: an I-frame),
  // so that a client that failed to decode gets back in step.
  virtual void request_key_frame() = 0;
  // docs/protocol.md 3.7: with `on`, encode() and encode_deferring() give their frame with
  // `hash_follows` and no hash (IBRAC: the derived frame's hash; video: the server's own decode
  // of the packet, and its hash), and finish_hash() computes it, once the frame's message is on
  // its way. Other frames (rest frames, references adopted) carry their hash as before.
  virtual void defer_hashes(bool on) = 0;
  // The hash of the last frame given with `hash_follows`, 16 hex digits. Call it before the
  // next encode.
  virtual StatusOr<std::string> finish_hash() = 0;
  // IBRAC: the cameras of the references the client holds (references ahead of the motion
  // are planned against them); empty where references ahead are not used (video).
  virtual std::vector<Camera> held_cameras() const { return {}; }
  // The video transports without references in the background (web_server.cpp,
  // frame_in_foreground): the camera of the reference the next frames are predicted from, and
  // a reference rendered for a view ahead of the drag that they are predicted from instead
  // (VideoStreamEncoder::place_reference_ahead). None and an error elsewhere.
  virtual std::optional<Camera> reference_camera() const { return std::nullopt; }
  virtual Status place_reference_ahead(const Camera&) {
    return Status(StatusCode::kInternal, "this transport places no references ahead");
  }
  // The same with the reference rendered elsewhere (server/idle_references.h), of which
  // `rendered_fraction` was rendered just now, in `render_ms`, for the next frame.
  virtual Status place_reference_ahead(Reference, double /*rendered_fraction*/,
                                       double /*render_ms*/) {
    return Status(StatusCode::kInternal, "this transport places no references ahead");
  }
  // A stream in exactly this one's state, which then encodes the same bytes for the same
  // cameras (the encoder is deterministic, bitstream.md section 9); null when the transport's
  // state cannot be copied (a video codec's). What first_frame_cache.h is built on.
  virtual std::unique_ptr<SessionStream> clone() const { return nullptr; }
};

// Whether this build can stream `t` (the video transports need the video encoder).
bool transport_available(Transport t);

StatusOr<std::unique_ptr<SessionStream>> create_session_stream(
    Transport transport, std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config, const VideoSettings& video);

// The video transports: IBRAC-built frames through VideoStreamEncoder (video_session_stream.cpp).
StatusOr<std::unique_ptr<SessionStream>> create_video_stream(
    Transport transport, std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config, const VideoSettings& video);

// The IBRAC transport (the only one of protocol version 1), unchanged on the wire.
StatusOr<std::unique_ptr<SessionStream>> create_ibrac_stream(
    std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config);

}  // namespace ibrac::server
