// VideoStreamEncoder: the server side of the video transports (docs/video-stream.md). IBRAC
// stays the accelerator: the Encoder runs unchanged (its reference policy, R_I from its own
// lossless reference, R_M on the possible hits only) and the frame it built is what a real video
// codec compresses (src/video/). The stream carries the codec's packets, the cameras, and the
// depth of an IBRAC reference whenever the client's preview reference would otherwise be more
// than `preview_spacing` degrees away from it. Every frame is also decoded here, as a client
// decodes it, for the hash a client checks and for PSNR.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "decoder/video_stream.h"
#include "encoder/encoder.h"
#include "render/model_renderer.h"
#include "video/video_decoder.h"
#include "video/video_encoder.h"

namespace ibrac {

// Degrees (view_change_degrees) between the client's preview reference and a new IBRAC
// reference beyond which the new reference's depth is sent. Measured on brainsmall orbit
// (docs/results.md, "Preview depth: what a drag needs"): with the default scale 8 a record
// costs about 400 bytes; 20 degrees keep the depth at 2-14% of the whole AV1 stream
// (whole-stream BD-rate +24.8% against SVT-AV1 on the full renders) and a drag's preview
// 1.1 dB below scale 2 every 30 degrees (the former defaults), for a quarter of the bytes.
inline constexpr double kDefaultPreviewSpacing = 20.0;

struct VideoStreamConfig {
  EncoderConfig ibrac;
  video::VideoEncoderConfig video;  // width and height are the stream's
  double preview_spacing = kDefaultPreviewSpacing;
  // dropped_bits -1: depth_bits - kDefaultPreviewKeptBits.
  PreviewDepthFormat preview_depth{kDefaultPreviewScale, -1};
  // VideoStreamFrame::shown, the RGB of the native decode: what the CLI's PSNR and PNGs need.
  // `serve` needs only the hash and leaves it out (the conversion cost 14 M instructions, about
  // 2 ms, of every frame before its message could go; docs/results.md, "The server's critical
  // path").
  bool shown_rgb = true;
};

// docs/video-stream.md 4.2, the encoder's rule: the reduced depth codes of a reference's
// full-resolution codes, one per block, the block's nearest surface (its largest code, codes
// being inverse depth; 0 only when the whole block is background), low bits dropped.
std::vector<uint16_t> reduce_preview_depth(const VideoSequenceHeader& seq,
                                           const PreviewDepthFormat& format,
                                           const std::vector<uint16_t>& codes);
// The payload of a `preview depth` record for those full-resolution codes.
std::vector<uint8_t> encode_preview_depth(const VideoSequenceHeader& seq,
                                          const PreviewDepthFormat& format,
                                          const std::vector<uint16_t>& codes);

struct VideoStreamFrame {
  std::vector<std::vector<uint8_t>> records;  // in stream order: [preview depth], video (or exact)
  FrameStats stats;  // of the IBRAC build (type I/P as IBRAC decided), bytes = sum of records
  double rendered_fraction = 0;    // pixels R_M ray-cast for this frame / frame pixels
  bool key = false;                // the video packet is a key frame
  bool exact = false;              // an `exact` record (encode_rest), no video packet
  bool preview_depth = false;      // the records start with a `preview depth` record
  size_t preview_depth_bytes = 0;  // its size (0 if none)
  ColorImage built;                // the frame IBRAC built and gave to the video encoder
  // What a client checks: for a video frame i420_hash of the native decode of its packet, for
  // an exact frame frame_hash (base/hash.h) of its RGB8 pixels.
  uint64_t hash = 0;
  // The packet is not decoded yet (set_deferred_check): no hash, no `shown`, no
  // video_decode_ms until finish_check().
  bool check_pending = false;
  // i420_to_rgb of that decode (exact frames: the render): what PSNR sees. Empty for a video
  // frame without VideoStreamConfig::shown_rgb.
  ColorImage shown;
  double video_encode_ms = 0, video_decode_ms = 0;
};

class VideoStreamEncoder {
 public:
  static StatusOr<std::unique_ptr<VideoStreamEncoder>> create(
      std::shared_ptr<const ModelRenderer> renderer, int width, int height,
      VideoStreamConfig config);

  const VideoSequenceHeader& header() const { return header_; }
  std::vector<uint8_t> sequence_header() const;  // the IBRV header
  // The WebCodecs codec string of this stream's packets (video::webcodecs_codec_string).
  std::string codec_string() const;

  // The next frame for `camera` (the stream's width and height); `key_frame` forces a video
  // key frame now (as does a pending request_key_frame()).
  StatusOr<VideoStreamFrame> encode(const Camera& camera, bool key_frame = false);
  // A server that renders references in the background: the frame IBRAC builds as a P-frame
  // from the current reference even when a new one is due (Encoder::encode_deferring_reference,
  // which says so in `*reference_due`).
  StatusOr<VideoStreamFrame> encode_deferring_reference(const Camera& camera, double max_fraction,
                                                        bool* reference_due);
  // A reference rendered elsewhere for this stream (render_reference with ibrac_walk_params())
  // becomes the one the next frames are predicted from. Only the server sees it: no record,
  // and no preview depth (its camera is not that of any frame the client shows).
  Status adopt_reference(Reference reference) {
    return ibrac_->adopt_reference(std::move(reference));
  }
  const SequenceHeader& ibrac_header() const { return ibrac_->header(); }
  // References placed ahead (the CLI's --reference-placement centered, for a known camera
  // path): renders now the IBRAC reference for `camera`, the camera of the later frame
  // `frame_number`; the frames before that one are predicted from it (R_I warps backwards as
  // well as forwards), and that frame itself shows the reference as it is. Only the server sees
  // references in a video stream, so their order is free; the packets stay in display order.
  Status place_reference(const Camera& camera, uint32_t frame_number);
  // `serve` without references in the background (on 2 cores a render beside the P-frames slows
  // them): when a drag needs a new reference, the server renders it for a view AHEAD of the
  // camera, where the drag goes (server/references_ahead.h), rather than for the camera itself.
  // The next frame is predicted from it, and so are the ones after as the camera passes it: the
  // frames lie on both sides of their reference, as with place_reference on a known path. The
  // next frame carries the render's cost (rendered_fraction 1, the render in rm_ms and
  // encode_ms) and, since no frame shows the reference's camera, its own depth as the client's
  // preview depth (Encoder::request_frame_depth) when the preview reference is far from it.
  Status place_reference_ahead(const Camera& camera);
  // The same with the reference rendered elsewhere (render_reference with ibrac_walk_params(),
  // e.g. partly in the server's idle time: server/idle_references.h), of which the caller
  // rendered `rendered_fraction` of the pixels just now in `render_ms`: the next frame carries
  // that part (its rendered_fraction grows by it, as the whole render's makes it 1).
  Status place_reference_ahead(Reference rendered, double rendered_fraction, double render_ms);
  // The camera of the reference the next frames are predicted from, if there is one.
  std::optional<Camera> reference_camera() const;
  // At rest: R_M's full render as an `exact` record (lossless). The video encoder, the video
  // decoder and IBRAC's reference are untouched; it becomes the client's preview reference.
  // Gives up with StatusCode::kCancelled, changing nothing, once `cancel` becomes true.
  StatusOr<VideoStreamFrame> encode_rest(const Camera& camera,
                                         const std::atomic<bool>* cancel = nullptr);
  // The next encode() sends a key frame (a client joined or reported a decode error).
  void request_key_frame() { key_requested_ = true; }

  // The server's own decode of a packet after the packet has gone (docs/protocol.md 3.7): with
  // `on`, encode() and encode_deferring_reference() return their video frame with
  // `check_pending` and no hash, and finish_check() decodes its packet and gives the hash. The
  // next frame does not need this frame's decoded picture (the codec holds its own), so only
  // the order matters: a packet still pending is decoded first by the next encode, since the
  // decoder must see every packet.
  void set_deferred_check(bool on) { deferred_check_ = on; }
  struct Check {
    uint64_t hash = 0;  // i420_hash of the decoded planes
    double decode_ms = 0;
  };
  // The pending packet's check; an error when there is none, or the native decoder refused it
  // (then the next frame is a key frame).
  StatusOr<Check> finish_check();

 private:
  VideoStreamEncoder() = default;
  // The frame IBRAC builds for `camera`: R_I and R_M as the Encoder decides, or the placed
  // reference itself on the frame it was placed for.
  StatusOr<EncodedFrame> build_frame(const Camera& camera);
  // The records of the frame IBRAC built for `camera`.
  StatusOr<VideoStreamFrame> encode_built(const Camera& camera, bool key_frame, EncodedFrame built);
  // The native decode of `packet` as a client decodes it: its hash and, with shown_rgb, its RGB.
  StatusOr<Check> decode_own(const std::vector<uint8_t>& packet, ColorImage* shown);

  std::shared_ptr<const ModelRenderer> renderer_;
  VideoStreamConfig config_;
  VideoSequenceHeader header_;
  std::unique_ptr<Encoder> ibrac_;
  std::unique_ptr<video::VideoEncoder> video_encoder_;
  std::unique_ptr<video::VideoDecoder> video_decoder_;
  std::optional<Camera> preview_camera_;  // the camera of the client's preview reference
  // The IBRAC reference whose depth was last considered (frame number and camera).
  std::optional<std::pair<uint32_t, Camera>> last_reference_;
  std::optional<uint32_t> placed_frame_;  // the frame a placed reference shows (not yet shown)
  double placed_rm_ms_ = 0;
  std::optional<double> ahead_render_ms_;  // place_reference_ahead's render, for the next frame
  double ahead_rendered_fraction_ = 1;     // and the fraction of the pixels it rendered
  uint32_t next_frame_ = 0;
  bool key_requested_ = false;
  bool deferred_check_ = false;
  std::optional<std::vector<uint8_t>> pending_packet_;  // encoded, not yet decoded here
};

}  // namespace ibrac
