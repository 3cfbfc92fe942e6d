#include "video/video_encoder.h"

extern "C" {
#include <libavutil/dict.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
}

#include <algorithm>
#include <string>
#include <thread>

#include "video/av_util.h"
#include "video/i420.h"

namespace ibrac::video {
namespace {

// Which encoder, with which options, for each codec (../shared/TOOLCHAIN.md, checked here: a
// packet for every frame at once, key frames on request).
const char* encoder_name(Codec codec) {
  switch (codec) {
    case Codec::kAv1:
      return "libaom-av1";
    case Codec::kVp9:
      return "libvpx-vp9";
    case Codec::kH264:
      return "libx264";
  }
  return "";
}

int max_crf(Codec codec) {
  return codec == Codec::kH264 ? 51 : 63;
}

}  // namespace

int default_crf(Codec codec) {
  switch (codec) {
    case Codec::kAv1:
      return 32;
    case Codec::kVp9:
      return 32;
    case Codec::kH264:
      return 23;
  }
  return -1;
}

Status check_video_size(Codec codec, int width, int height) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    return limit_exceeded("video size " + size + " is outside 1..8192");
  if (static_cast<uint64_t>(width) * static_cast<uint64_t>(height) > 4096ull * 4096ull)
    return limit_exceeded("video size " + size + " is more than 4096x4096 pixels");
  if (codec == Codec::kH264 && (width % 2 || height % 2))
    return invalid_argument("video size " + size + ": H.264 4:2:0 needs an even width and height");
  return Status::Ok();
}

struct VideoEncoder::State {
  av::CodecContextPtr ctx;
  av::FramePtr frame;
  av::PacketPtr packet;
  I420Image yuv;
  int64_t next_pts = 0;
};

VideoEncoder::VideoEncoder(const VideoEncoderConfig& config)
    : config_(config), state_(std::make_unique<State>()) {}
VideoEncoder::~VideoEncoder() = default;

StatusOr<std::unique_ptr<VideoEncoder>> VideoEncoder::create(const VideoEncoderConfig& config) {
  IBRAC_RETURN_IF_ERROR(check_video_size(config.codec, config.width, config.height));
  if (config.crf < -1 || config.crf > max_crf(config.codec))
    return invalid_argument("--crf " + std::to_string(config.crf) + " is outside 0.." +
                            std::to_string(max_crf(config.codec)) + " for " +
                            codec_name(config.codec));
  if (config.max_bitrate < 0) return invalid_argument("--max-bitrate must be >= 0");
  if (!(config.fps > 0 && config.fps <= 1000)) return invalid_argument("fps must be in (0, 1000]");
  // The CLI and the server report errors themselves, one line each; libav's own log lines
  // (encoder banners, decoder complaints about damaged packets) would only repeat them.
  av_log_set_level(AV_LOG_QUIET);
  const AVCodec* codec = avcodec_find_encoder_by_name(encoder_name(config.codec));
  if (!codec)
    return unsupported(std::string("this libavcodec has no ") + encoder_name(config.codec) +
                       " encoder");
  std::unique_ptr<VideoEncoder> enc(new VideoEncoder(config));
  State& s = *enc->state_;
  s.ctx.reset(avcodec_alloc_context3(codec));
  if (!s.ctx) return Status(StatusCode::kInternal, "cannot allocate a codec context");
  AVCodecContext* c = s.ctx.get();
  c->width = config.width;
  c->height = config.height;
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->framerate = av_d2q(config.fps, 100000);
  c->time_base = av_inv_q(c->framerate);
  // Key frames only when asked (a joining client, a scene change, a decode error).
  c->gop_size = 1 << 30;
  c->keyint_min = 1;
  c->max_b_frames = 0;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  c->thread_count = config.threads > 0 ? config.threads : static_cast<int>(std::min(cores, 8u));
  // docs/video-stream.md section 6: what rgb_to_i420 produced, stated in the bitstream.
  c->color_primaries = AVCOL_PRI_BT709;
  c->color_trc = AVCOL_TRC_BT709;
  c->colorspace = AVCOL_SPC_BT709;
  c->color_range = AVCOL_RANGE_MPEG;
  c->chroma_sample_location = AVCHROMA_LOC_LEFT;
  if (config.max_bitrate > 0) {
    c->rc_max_rate = config.max_bitrate;
    c->rc_buffer_size = static_cast<int>(std::min<int64_t>(config.max_bitrate, 1 << 30));
    // libaom and libvpx: crf with a bit rate is their constrained-quality mode.
    if (config.codec != Codec::kH264) c->bit_rate = config.max_bitrate;
  }
  AVDictionary* opts = nullptr;
  switch (config.codec) {
    case Codec::kAv1:
      av_dict_set(&opts, "usage", "realtime", 0);
      av_dict_set(&opts, "cpu-used", "8", 0);
      av_dict_set(&opts, "lag-in-frames", "0", 0);
      // The rate costs of coefficients, modes and motion vectors updated once a tile (these
      // frames are one tile: once a frame) rather than every superblock: on brainsmall.den that
      // was 55% of libaom's instructions for the same bytes and PSNR (docs/results.md, "The
      // video path without IBRAC records"). Quantization matrices (enable-qm) stay off: at the
      // default crf's PSNR they cost builtin:mesh more bytes, and no crf with the qm-min/qm-max
      // tried beats crf 32 on every scene (docs/results.md, "AV1 quantization matrices").
      av_dict_set(&opts, "aom-params",
                  "coeff-cost-upd-freq=2:mode-cost-upd-freq=2:mv-cost-upd-freq=2", 0);
      break;
    case Codec::kVp9:
      av_dict_set(&opts, "deadline", "realtime", 0);
      av_dict_set(&opts, "cpu-used", "8", 0);
      av_dict_set(&opts, "lag-in-frames", "0", 0);
      av_dict_set(&opts, "row-mt", "1", 0);
      break;
    case Codec::kH264:
      av_dict_set(&opts, "preset", "veryfast", 0);
      av_dict_set(&opts, "tune", "zerolatency", 0);
      av_dict_set(&opts, "profile", "high", 0);
      av_dict_set(&opts, "forced-idr", "1", 0);
      c->level = h264_level_idc(config.width, config.height);
      break;
  }
  const int crf = config.crf >= 0 ? config.crf : default_crf(config.codec);
  av_dict_set(&opts, "crf", std::to_string(crf).c_str(), 0);
  const int err = avcodec_open2(c, codec, &opts);
  const bool leftover = av_dict_count(opts) > 0;
  av_dict_free(&opts);
  if (err < 0)
    return av::error(StatusCode::kInternal,
                     std::string("cannot open the ") + encoder_name(config.codec) + " encoder",
                     err);
  if (leftover)
    return Status(StatusCode::kInternal,
                  std::string(encoder_name(config.codec)) + " did not take all its options");
  s.frame.reset(av_frame_alloc());
  s.packet.reset(av_packet_alloc());
  if (!s.frame || !s.packet) return Status(StatusCode::kInternal, "cannot allocate a frame");
  s.frame->format = c->pix_fmt;
  s.frame->width = c->width;
  s.frame->height = c->height;
  s.frame->color_primaries = c->color_primaries;
  s.frame->color_trc = c->color_trc;
  s.frame->colorspace = c->colorspace;
  s.frame->color_range = c->color_range;
  const int buf = av_frame_get_buffer(s.frame.get(), 0);
  if (buf < 0) return av::error(StatusCode::kInternal, "cannot allocate a picture", buf);
  return enc;
}

StatusOr<Packet> VideoEncoder::encode(const ColorImage& image, bool key_frame) {
  State& s = *state_;
  if (image.width != config_.width || image.height != config_.height)
    return invalid_argument("video frame is " + std::to_string(image.width) + "x" +
                            std::to_string(image.height) + ", the encoder's size is " +
                            std::to_string(config_.width) + "x" + std::to_string(config_.height));
  const bool key = key_frame || s.next_pts == 0;
  rgb_to_i420(image, &s.yuv);
  AVFrame* f = s.frame.get();
  const int err_writable = av_frame_make_writable(f);
  if (err_writable < 0)
    return av::error(StatusCode::kInternal, "cannot write the picture", err_writable);
  const uint8_t* planes[3] = {s.yuv.y.data(), s.yuv.u.data(), s.yuv.v.data()};
  const int widths[3] = {s.yuv.width, s.yuv.chroma_width(), s.yuv.chroma_width()};
  const int heights[3] = {s.yuv.height, s.yuv.chroma_height(), s.yuv.chroma_height()};
  for (int p = 0; p < 3; ++p)
    for (int y = 0; y < heights[p]; ++y)
      std::copy_n(planes[p] + static_cast<size_t>(y) * widths[p], widths[p],
                  f->data[p] + static_cast<ptrdiff_t>(y) * f->linesize[p]);
  f->pts = s.next_pts++;
  f->pict_type = key ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
  const char* name = encoder_name(config_.codec);
  const int sent = avcodec_send_frame(s.ctx.get(), f);
  if (sent < 0)
    return av::error(StatusCode::kInternal, std::string(name) + " refused a frame", sent);
  Packet out;
  const int got = avcodec_receive_packet(s.ctx.get(), s.packet.get());
  if (got == AVERROR(EAGAIN))
    return Status(StatusCode::kInternal,
                  std::string(name) + " held a frame back (not in low-delay mode)");
  if (got < 0) return av::error(StatusCode::kInternal, std::string(name) + " failed", got);
  out.data.assign(s.packet->data, s.packet->data + s.packet->size);
  out.key = (s.packet->flags & AV_PKT_FLAG_KEY) != 0;
  av_packet_unref(s.packet.get());
  // One frame in, one packet out: a second packet would be a frame the stream has no record for.
  const int more = avcodec_receive_packet(s.ctx.get(), s.packet.get());
  if (more >= 0) {
    av_packet_unref(s.packet.get());
    return Status(StatusCode::kInternal, std::string(name) + " gave two packets for one frame");
  }
  if (key && !out.key)
    return Status(StatusCode::kInternal, std::string(name) + " ignored a key-frame request");
  return out;
}

}  // namespace ibrac::video
