#include "encoder/video_stream_encoder.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "base/hash.h"
#include "decoder/intra_codec.h"
#include "decoder/predicted_frame.h"
#include "encoder/range_encoder.h"
#include "video/i420.h"

namespace ibrac {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

void finish_stats(VideoStreamFrame* f, int width, int height) {
  size_t bytes = 0;
  for (const auto& r : f->records) bytes += r.size();
  f->stats.bytes = bytes;
  f->stats.bpp = 8.0 * static_cast<double>(bytes) / (static_cast<double>(width) * height);
}

}  // namespace

std::vector<uint16_t> reduce_preview_depth(const VideoSequenceHeader& seq,
                                           const PreviewDepthFormat& format,
                                           const std::vector<uint16_t>& codes) {
  const int s = format.scale, k = format.dropped_bits;
  const int sw = preview_depth_width(seq, format), sh = preview_depth_height(seq, format);
  std::vector<uint16_t> out(static_cast<size_t>(sw) * sh, 0);
  for (int y = 0; y < seq.height; ++y)
    for (int x = 0; x < seq.width; ++x) {
      const uint16_t c = codes[static_cast<size_t>(y) * seq.width + x];
      uint16_t& o = out[static_cast<size_t>(y / s) * sw + x / s];
      if (c != 0) o = std::max<uint16_t>(o, static_cast<uint16_t>(((c - 1) >> k) + 1));
    }
  return out;
}

std::vector<uint8_t> encode_preview_depth(const VideoSequenceHeader& seq,
                                          const PreviewDepthFormat& format,
                                          const std::vector<uint16_t>& codes) {
  std::vector<uint16_t> reduced = reduce_preview_depth(seq, format, codes);
  RangeEncoder rc;
  (void)code_depth(rc, preview_depth_width(seq, format), preview_depth_height(seq, format),
                   preview_depth_max_code(seq, format), reduced.data());
  return rc.finish();
}

StatusOr<std::unique_ptr<VideoStreamEncoder>> VideoStreamEncoder::create(
    std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    VideoStreamConfig config) {
  if (!(config.preview_spacing >= 0 && config.preview_spacing <= 360))
    return invalid_argument("--preview-spacing must be in [0, 360]");
  const int ps = config.preview_depth.scale;
  if (ps != 1 && ps != 2 && ps != 4 && ps != 8)
    return invalid_argument("--preview-scale must be 1, 2, 4 or 8, got " + std::to_string(ps));
  if (config.preview_depth.dropped_bits < 0)
    config.preview_depth.dropped_bits = config.ibrac.depth_bits - kDefaultPreviewKeptBits;
  if (config.preview_depth.dropped_bits > config.ibrac.depth_bits - 8)
    return invalid_argument(
        "--preview-drop-bits " + std::to_string(config.preview_depth.dropped_bits) +
        " is more than --depth-bits - 8 = " + std::to_string(config.ibrac.depth_bits - 8));
  std::unique_ptr<VideoStreamEncoder> e(new VideoStreamEncoder());
  // The IBRAC frames built here feed the video codec and never leave the server: near-lossless
  // coding (bitstream.md 5.5) would only add the codec's loss to its own.
  config.ibrac.near = 0;
  // Nor do their records: nothing reads them, so nothing is entropy-coded (0.3-0.6 ms of a
  // brainsmall P-frame, 15 ms of an I-frame; docs/results.md, "The video path without IBRAC
  // records"). The frames are the same bit for bit (uncoded_frame.h).
  config.ibrac.code_records = false;
  IBRAC_ASSIGN_OR_RETURN(e->ibrac_, Encoder::create(renderer, width, height, config.ibrac));
  config.video.width = width;
  config.video.height = height;
  IBRAC_ASSIGN_OR_RETURN(e->video_encoder_, video::VideoEncoder::create(config.video));
  IBRAC_ASSIGN_OR_RETURN(e->video_decoder_,
                         video::VideoDecoder::create(config.video.codec, width, height));
  const SequenceHeader& ih = e->ibrac_->header();
  VideoSequenceHeader& h = e->header_;
  h.width = width;
  h.height = height;
  h.bounds = ih.bounds;
  h.background = ih.background;
  h.depth_bits = ih.depth_bits;
  h.codec = static_cast<VideoCodecId>(config.video.codec);
  h.color = kColorBt709Limited;
  e->renderer_ = std::move(renderer);
  e->config_ = config;
  return e;
}

std::vector<uint8_t> VideoStreamEncoder::sequence_header() const {
  return write_video_sequence_header(header_);
}

std::string VideoStreamEncoder::codec_string() const {
  return video::webcodecs_codec_string(config_.video.codec, header_.width, header_.height);
}

Status VideoStreamEncoder::place_reference(const Camera& camera, uint32_t frame_number) {
  const auto start = Clock::now();
  IBRAC_RETURN_IF_ERROR(ibrac_->take_reference(camera, frame_number));
  placed_frame_ = frame_number;
  placed_rm_ms_ = ms_since(start);
  return Status::Ok();
}

Status VideoStreamEncoder::place_reference_ahead(const Camera& camera) {
  const auto start = Clock::now();
  placed_frame_.reset();
  IBRAC_RETURN_IF_ERROR(ibrac_->take_reference(camera, next_frame_));
  ibrac_->request_frame_depth();
  ahead_render_ms_ = ms_since(start);
  ahead_rendered_fraction_ = 1;
  return Status::Ok();
}

Status VideoStreamEncoder::place_reference_ahead(Reference rendered, double rendered_fraction,
                                                 double render_ms) {
  placed_frame_.reset();
  IBRAC_RETURN_IF_ERROR(ibrac_->adopt_reference(std::move(rendered)));
  ibrac_->request_frame_depth();
  ahead_render_ms_ = render_ms;
  ahead_rendered_fraction_ = std::clamp(rendered_fraction, 0.0, 1.0);
  return Status::Ok();
}

std::optional<Camera> VideoStreamEncoder::reference_camera() const {
  const std::optional<Reference>& ref = ibrac_->reference();
  if (!ref) return std::nullopt;
  return ref->camera;
}

StatusOr<EncodedFrame> VideoStreamEncoder::build_frame(const Camera& camera) {
  const std::optional<Reference>& ref = ibrac_->reference();
  const bool shows_placed = placed_frame_ && *placed_frame_ == next_frame_;
  if (placed_frame_ && *placed_frame_ <= next_frame_) placed_frame_.reset();
  if (!shows_placed || !ref || !(ref->camera == camera)) return ibrac_->encode(camera);
  // The frame a placed reference was rendered for: R_M's render is the frame, counted here
  // as a reference like an I-frame of the .ibrac stream.
  EncodedFrame built;
  built.stats.type = FrameType::kIntra;
  built.stats.residual_fraction = 1.0;
  built.stats.residual_pixels = static_cast<uint32_t>(ref->color.pixels.size() / 3);
  built.stats.rm_ms = built.stats.encode_ms = placed_rm_ms_;
  built.derived = ref->color;
  return built;
}

StatusOr<VideoStreamFrame> VideoStreamEncoder::encode(const Camera& camera, bool key_frame) {
  IBRAC_ASSIGN_OR_RETURN(EncodedFrame built, build_frame(camera));
  const std::optional<double> ahead_ms = std::exchange(ahead_render_ms_, std::nullopt);
  if (ahead_ms) {
    built.stats.rm_ms += *ahead_ms;
    built.stats.encode_ms += *ahead_ms;
  }
  StatusOr<VideoStreamFrame> out = encode_built(camera, key_frame, std::move(built));
  // R_M rendered a whole frame for it (or what the idle cores left of one) and its possible
  // hits: the field is a fraction.
  if (out.ok() && ahead_ms)
    out->rendered_fraction = std::min(1.0, out->rendered_fraction + ahead_rendered_fraction_);
  return out;
}

StatusOr<VideoStreamFrame> VideoStreamEncoder::encode_deferring_reference(const Camera& camera,
                                                                          double max_fraction,
                                                                          bool* reference_due) {
  placed_frame_.reset();  // a server places no references ahead
  IBRAC_ASSIGN_OR_RETURN(EncodedFrame built, ibrac_->encode_deferring_reference(
                                                 camera, false, max_fraction, reference_due));
  return encode_built(camera, false, std::move(built));
}

StatusOr<VideoStreamFrame> VideoStreamEncoder::encode_built(const Camera& camera, bool key_frame,
                                                            EncodedFrame built) {
  VideoStreamFrame out;
  out.stats = built.stats;
  out.stats.frame = next_frame_;
  // R_M ray-cast the whole frame for a new reference, else the possible hits only.
  out.rendered_fraction = built.stats.residual_fraction;

  // A new IBRAC reference, at the frame that shows its camera (a placed reference is rendered
  // earlier): its depth goes to the client only when the client's preview reference is far
  // from it, so depth costs few bytes (docs/video-stream.md 4.2). The client pairs the depth
  // with this frame's decoded picture.
  const std::optional<Reference>& ref = ibrac_->reference();
  const bool new_reference =
      ref && (!last_reference_ || last_reference_->first != ref->frame_number ||
              !(last_reference_->second == ref->camera));
  const auto send_preview_depth = [&](const std::vector<uint16_t>& codes) {
    const double away = preview_camera_ ? view_change_degrees(*preview_camera_, camera,
                                                              ibrac_->header().bounds.center())
                                        : 1e9;
    if (!(away > config_.preview_spacing)) return;
    VideoRecord r;
    r.type = VideoRecordType::kPreviewDepth;
    r.frame_number = next_frame_;
    r.camera = camera;
    r.depth_format = config_.preview_depth;
    out.records.push_back(
        write_video_record(r, encode_preview_depth(header_, r.depth_format, codes)));
    out.preview_depth = true;
    out.preview_depth_bytes = out.records.back().size();
    preview_camera_ = camera;
  };
  if (new_reference && ref->camera == camera) {
    last_reference_ = std::make_pair(ref->frame_number, ref->camera);
    send_preview_depth(ref->depth_code);
  } else if (!built.depth_code.empty()) {
    // A reference placed ahead (place_reference_ahead): no frame shows its camera, so the
    // client's preview gets this frame's own depth, paired with its picture as always.
    send_preview_depth(built.depth_code);
  }

  // The decoder must see the packets in order: one whose check nobody asked for goes first.
  if (pending_packet_) (void)finish_check();
  const bool key = key_frame || key_requested_;
  key_requested_ = false;
  const auto enc_start = Clock::now();
  IBRAC_ASSIGN_OR_RETURN(video::Packet packet, video_encoder_->encode(built.derived, key));
  out.video_encode_ms = ms_since(enc_start);
  if (deferred_check_) {
    pending_packet_ = packet.data;
    out.check_pending = true;
  } else {
    IBRAC_ASSIGN_OR_RETURN(Check check,
                           decode_own(packet.data, config_.shown_rgb ? &out.shown : nullptr));
    out.hash = check.hash;
    out.video_decode_ms = check.decode_ms;
  }
  out.key = packet.key;

  VideoRecord r;
  r.type = VideoRecordType::kVideo;
  r.key = packet.key;
  r.frame_number = next_frame_;  // no camera: docs/video-stream.md 4.1
  out.records.push_back(write_video_record(r, packet.data));
  out.built = std::move(built.derived);
  finish_stats(&out, header_.width, header_.height);
  ++next_frame_;
  return out;
}

StatusOr<VideoStreamEncoder::Check> VideoStreamEncoder::decode_own(
    const std::vector<uint8_t>& packet, ColorImage* shown) {
  const auto dec_start = Clock::now();
  StatusOr<video::I420Image> decoded = video_decoder_->decode(packet);
  Check check;
  check.decode_ms = ms_since(dec_start);
  if (!decoded.ok()) {
    key_requested_ = true;  // our decoder is out of step now, and so is every client's
    return Status(StatusCode::kInternal,
                  "the native decoder refused our own packet: " + decoded.status().message());
  }
  check.hash = video::i420_hash(*decoded);
  if (shown) video::i420_to_rgb(*decoded, shown);
  return check;
}

StatusOr<VideoStreamEncoder::Check> VideoStreamEncoder::finish_check() {
  if (!pending_packet_) return Status(StatusCode::kInternal, "no video frame awaits its check");
  const std::vector<uint8_t> packet = std::move(*pending_packet_);
  pending_packet_.reset();
  return decode_own(packet, nullptr);
}

StatusOr<VideoStreamFrame> VideoStreamEncoder::encode_rest(const Camera& camera,
                                                           const std::atomic<bool>* cancel) {
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  const auto start = Clock::now();
  VideoStreamFrame out;
  FrameStats& st = out.stats;
  st.frame = next_frame_;
  st.type = FrameType::kIntra;
  const auto rm_start = Clock::now();
  std::optional<Reference> rendered =
      render_reference(*renderer_, camera, walk_params_of(ibrac_->header()), next_frame_, cancel);
  if (!rendered) return cancelled("the full render was cancelled");
  Reference& ref = *rendered;
  st.rm_ms = ms_since(rm_start);
  const auto ec_start = Clock::now();
  std::vector<uint16_t> codes = ref.depth_code;
  ColorImage color = ref.color;
  RangeEncoder rc;
  (void)code_intra(rc, header_.width, header_.height, (1u << header_.depth_bits) - 1u, codes.data(),
                   color.pixels.data());
  VideoRecord r;
  r.type = VideoRecordType::kExact;
  r.frame_number = next_frame_;
  r.camera = camera;
  out.records.push_back(write_video_record(r, rc.finish()));
  st.entropy_ms = ms_since(ec_start);
  const size_t n = static_cast<size_t>(header_.width) * header_.height;
  st.residual_fraction = 1.0;
  st.residual_pixels = static_cast<uint32_t>(n);
  out.rendered_fraction = 1.0;
  out.exact = true;
  out.hash = frame_hash(ref.color);
  out.shown = ref.color;
  out.built = std::move(ref.color);
  preview_camera_ = camera;  // the client now warps from this exact frame
  finish_stats(&out, header_.width, header_.height);
  st.encode_ms = ms_since(start);
  ++next_frame_;
  return out;
}

}  // namespace ibrac
