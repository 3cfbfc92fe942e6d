#include "video/video_decoder.h"

extern "C" {
#include <libavutil/log.h>
#include <libavutil/pixdesc.h>
}

#include <algorithm>
#include <string>

#include "video/av_util.h"
#include "video/video_encoder.h"

namespace ibrac::video {
namespace {

const char* decoder_name(Codec codec) {
  switch (codec) {
    case Codec::kAv1:
      return "libdav1d";
    case Codec::kVp9:
      return "vp9";
    case Codec::kH264:
      return "h264";
  }
  return "";
}

// A packet larger than this cannot be a picture of the stream's size (docs/video-stream.md 5).
uint64_t max_packet_bytes(int width, int height) {
  return 1024 + 8ull * static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
}

}  // namespace

struct VideoDecoder::State {
  av::CodecContextPtr ctx;
  av::FramePtr frame, spare;
  av::PacketPtr packet;
};

VideoDecoder::VideoDecoder(Codec codec, int width, int height)
    : codec_(codec), width_(width), height_(height), state_(std::make_unique<State>()) {}
VideoDecoder::~VideoDecoder() = default;

StatusOr<std::unique_ptr<VideoDecoder>> VideoDecoder::create(Codec codec, int width, int height) {
  IBRAC_RETURN_IF_ERROR(check_video_size(codec, width, height));
  av_log_set_level(AV_LOG_QUIET);  // errors come back as Statuses (video_encoder.cpp says why)
  const AVCodec* dec = avcodec_find_decoder_by_name(decoder_name(codec));
  if (!dec)
    return unsupported(std::string("this libavcodec has no ") + decoder_name(codec) + " decoder");
  std::unique_ptr<VideoDecoder> d(new VideoDecoder(codec, width, height));
  State& s = *d->state_;
  s.ctx.reset(avcodec_alloc_context3(dec));
  if (!s.ctx) return Status(StatusCode::kInternal, "cannot allocate a codec context");
  AVCodecContext* c = s.ctx.get();
  // One packet in, its picture out at once: no frame threads (they delay output by a frame
  // per thread), low delay, and errors reported instead of concealed.
  c->thread_count = 1;
  c->thread_type = FF_THREAD_SLICE;
  c->flags |= AV_CODEC_FLAG_LOW_DELAY;
  c->err_recognition = AV_EF_EXPLODE | AV_EF_BITSTREAM | AV_EF_BUFFER;
  c->width = width;
  c->height = height;
  const int err = avcodec_open2(c, dec, nullptr);
  if (err < 0)
    return av::error(StatusCode::kInternal,
                     std::string("cannot open the ") + decoder_name(codec) + " decoder", err);
  s.frame.reset(av_frame_alloc());
  s.spare.reset(av_frame_alloc());
  s.packet.reset(av_packet_alloc());
  if (!s.frame || !s.spare || !s.packet)
    return Status(StatusCode::kInternal, "cannot allocate a frame");
  return d;
}

void VideoDecoder::packet_lost() {
  need_key_ = true;
  avcodec_flush_buffers(state_->ctx.get());
}

StatusOr<I420Image> VideoDecoder::decode(std::span<const uint8_t> bytes) {
  State& s = *state_;
  const char* name = codec_name(codec_);
  // Every failure leaves the decoder waiting for a key frame, with its state flushed.
  auto fail = [&](Status status) {
    need_key_ = true;
    avcodec_flush_buffers(s.ctx.get());
    return status;
  };
  if (bytes.empty()) return fail(corrupt(std::string(name) + " packet is empty"));
  if (bytes.size() > max_packet_bytes(width_, height_))
    return fail(limit_exceeded(std::string(name) + " packet of " + std::to_string(bytes.size()) +
                               " bytes is larger than a " + std::to_string(width_) + "x" +
                               std::to_string(height_) + " picture can be"));
  const int grown = av_new_packet(s.packet.get(), static_cast<int>(bytes.size()));
  if (grown < 0) return fail(av::error(StatusCode::kInternal, "cannot allocate a packet", grown));
  std::copy(bytes.begin(), bytes.end(), s.packet->data);
  const int sent = avcodec_send_packet(s.ctx.get(), s.packet.get());
  av_packet_unref(s.packet.get());
  if (sent < 0)
    return fail(av::error(StatusCode::kCorrupt, std::string(name) + " packet is damaged", sent));
  const int got = avcodec_receive_frame(s.ctx.get(), s.frame.get());
  if (got == AVERROR(EAGAIN))
    return fail(corrupt(std::string(name) + " packet gave no picture (damaged or not a frame)"));
  if (got < 0)
    return fail(av::error(StatusCode::kCorrupt, std::string(name) + " packet is damaged", got));
  AVFrame* f = s.frame.get();
  struct Unref {
    AVFrame* f;
    ~Unref() { av_frame_unref(f); }
  } unref{f};
  if (f->decode_error_flags || (f->flags & AV_FRAME_FLAG_CORRUPT))
    return fail(corrupt(std::string(name) + " packet decoded with errors (damaged)"));
  if (f->width != width_ || f->height != height_ || f->format != AV_PIX_FMT_YUV420P) {
    const char* fmt = av_get_pix_fmt_name(static_cast<AVPixelFormat>(f->format));
    return fail(corrupt(std::string(name) + " packet is a " + std::to_string(f->width) + "x" +
                        std::to_string(f->height) + " " + (fmt ? fmt : "unknown") +
                        " picture, the stream's is " + std::to_string(width_) + "x" +
                        std::to_string(height_) + " yuv420p"));
  }
  const bool key = f->key_frame != 0;
  if (need_key_ && !key)
    return fail(corrupt(std::string(name) +
                        " packet is not a key frame, and the decoder waits for one (after the "
                        "start or a damaged packet)"));
  I420Image out;
  out.width = width_;
  out.height = height_;
  out.y.resize(static_cast<size_t>(width_) * height_);
  out.u.resize(static_cast<size_t>(out.chroma_width()) * out.chroma_height());
  out.v.resize(out.u.size());
  uint8_t* planes[3] = {out.y.data(), out.u.data(), out.v.data()};
  const int widths[3] = {width_, out.chroma_width(), out.chroma_width()};
  const int heights[3] = {height_, out.chroma_height(), out.chroma_height()};
  for (int p = 0; p < 3; ++p)
    for (int y = 0; y < heights[p]; ++y)
      std::copy_n(f->data[p] + static_cast<ptrdiff_t>(y) * f->linesize[p], widths[p],
                  planes[p] + static_cast<size_t>(y) * widths[p]);
  // A second picture from one packet would belong to no record.
  if (avcodec_receive_frame(s.ctx.get(), s.spare.get()) >= 0) {
    av_frame_unref(s.spare.get());
    return fail(corrupt(std::string(name) + " packet holds more than one picture"));
  }
  need_key_ = false;
  return out;
}

}  // namespace ibrac::video
