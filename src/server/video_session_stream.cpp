// The video transports (docs/protocol.md 2.1): IBRAC builds each frame,
// VideoStreamEncoder compresses it and writes the records of
// docs/video-stream.md; this adapter only puts a frame's records into one
// binary message and names what the client will show.
#include "base/hash.h"
#include "decoder/predicted_frame.h"
#include "encoder/video_stream_encoder.h"
#include "server/session_stream.h"
#include "video/video_codec.h"
#include "video/video_encoder.h"

namespace ibrac::server {
namespace {

video::Codec codec_of(Transport t) {
  switch (t) {
    case Transport::kVp9:
      return video::Codec::kVp9;
    case Transport::kH264:
      return video::Codec::kH264;
    default:
      return video::Codec::kAv1;
  }
}

class VideoStream final : public SessionStream {
 public:
  VideoStream(std::unique_ptr<VideoStreamEncoder> encoder, Transport transport, std::string codec,
              Aabb bounds, int crf)
      : encoder_(std::move(encoder)),
        transport_(transport),
        codec_(std::move(codec)),
        bounds_(bounds),
        crf_(crf) {}

  Transport transport() const override { return transport_; }
  std::string codec_string() const override { return codec_; }
  std::vector<uint8_t> sequence_header() const override { return encoder_->sequence_header(); }
  Aabb bounds() const override { return bounds_; }
  int crf() const override { return crf_; }

  StatusOr<SessionFrame> encode(const Camera& camera) override {
    StatusOr<VideoStreamFrame> f = encoder_->encode(camera);
    if (!f.ok()) return f.status();
    return to_session_frame(std::move(*f), FrameKind::kVideo);
  }
  StatusOr<SessionFrame> encode_rest(const Camera& camera,
                                     const std::atomic<bool>* cancel) override {
    StatusOr<VideoStreamFrame> f = encoder_->encode_rest(camera, cancel);
    if (!f.ok()) return f.status();
    return to_session_frame(std::move(*f), FrameKind::kExact);
  }
  StatusOr<SessionFrame> encode_deferring(const Camera& camera, double max_fraction,
                                          bool* reference_due) override {
    StatusOr<VideoStreamFrame> f =
        encoder_->encode_deferring_reference(camera, max_fraction, reference_due);
    if (!f.ok()) return f.status();
    return to_session_frame(std::move(*f), FrameKind::kVideo);
  }
  WalkParams walk_params() const override { return walk_params_of(encoder_->ibrac_header()); }
  StatusOr<std::optional<SessionFrame>> adopt_reference(Reference reference, bool) override {
    IBRAC_RETURN_IF_ERROR(encoder_->adopt_reference(std::move(reference)));
    return std::optional<SessionFrame>();
  }
  std::optional<Camera> reference_camera() const override { return encoder_->reference_camera(); }
  Status place_reference_ahead(const Camera& camera) override {
    return encoder_->place_reference_ahead(camera);
  }
  Status place_reference_ahead(Reference rendered, double rendered_fraction,
                               double render_ms) override {
    return encoder_->place_reference_ahead(std::move(rendered), rendered_fraction, render_ms);
  }
  void request_key_frame() override { encoder_->request_key_frame(); }
  void defer_hashes(bool on) override { encoder_->set_deferred_check(on); }
  StatusOr<std::string> finish_hash() override {
    IBRAC_ASSIGN_OR_RETURN(VideoStreamEncoder::Check check, encoder_->finish_check());
    return hex64(check.hash);
  }

 private:
  static SessionFrame to_session_frame(VideoStreamFrame f, FrameKind kind) {
    SessionFrame s;
    for (const std::vector<uint8_t>& r : f.records)
      s.bytes.insert(s.bytes.end(), r.begin(), r.end());
    s.stats = f.stats;
    s.hash_follows = f.check_pending;
    if (!s.hash_follows) s.hash = hex64(f.hash);
    s.kind = kind;
    s.key = f.key;
    s.rendered_fraction = f.rendered_fraction;
    s.depth_bytes = f.preview_depth_bytes;
    s.video_encode_ms = f.video_encode_ms;
    return s;
  }

  std::unique_ptr<VideoStreamEncoder> encoder_;
  Transport transport_;
  std::string codec_;
  Aabb bounds_;
  int crf_;
};

}  // namespace

StatusOr<std::unique_ptr<SessionStream>> create_video_stream(
    Transport transport, std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config, const VideoSettings& settings) {
  VideoStreamConfig c;
  c.ibrac = config;
  c.video.codec = codec_of(transport);
  c.video.width = width;
  c.video.height = height;
  c.video.crf = settings.crf;
  c.video.max_bitrate = settings.max_bitrate;
  c.preview_depth.scale = settings.preview_scale;
  c.preview_spacing = settings.preview_spacing;
  c.shown_rgb = false;  // only the hash of the server's own decode goes to the client
  IBRAC_ASSIGN_OR_RETURN(
      std::unique_ptr<VideoStreamEncoder> encoder,
      VideoStreamEncoder::create(std::move(renderer), width, height, std::move(c)));
  std::string codec = encoder->codec_string();
  const Aabb bounds = encoder->header().bounds;
  return std::unique_ptr<SessionStream>(
      new VideoStream(std::move(encoder), transport, std::move(codec), bounds,
                      settings.crf >= 0 ? settings.crf : video::default_crf(codec_of(transport))));
}

}  // namespace ibrac::server
