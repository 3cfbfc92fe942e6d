#include "video/video_file_writer.h"

extern "C" {
#include <libavcodec/bsf.h>
#include <libavutil/log.h>
#include <libavutil/mem.h>
}

#include <algorithm>
#include <cstring>

#include "video/av_util.h"

namespace ibrac::video {
namespace {

std::string extension_of(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

AVCodecID codec_id(Codec codec) {
  switch (codec) {
    case Codec::kAv1:
      return AV_CODEC_ID_AV1;
    case Codec::kVp9:
      return AV_CODEC_ID_VP9;
    case Codec::kH264:
      return AV_CODEC_ID_H264;
  }
  return AV_CODEC_ID_NONE;
}

}  // namespace

struct VideoFileWriter::State {
  AVFormatContext* fmt = nullptr;
  AVStream* stream = nullptr;
  AVRational frame_time{1, 30};
  bool header_written = false;
  bool finished = false;
  ~State() {
    if (fmt) {
      if (fmt->pb) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
    }
  }
};

VideoFileWriter::VideoFileWriter(std::string path, Codec codec)
    : path_(std::move(path)), codec_(codec), state_(std::make_unique<State>()) {}
VideoFileWriter::~VideoFileWriter() = default;

namespace {

// The muxer for the path's extension, or null when the codec cannot go in it.
const char* format_for(const std::string& path, Codec codec) {
  const std::string ext = extension_of(path);
  if (ext == "ivf" && codec != Codec::kH264) return "ivf";
  if (ext == "webm" && codec != Codec::kH264) return "webm";
  if (ext == "mp4") return "mp4";
  return nullptr;
}

}  // namespace

Status VideoFileWriter::check_container(const std::string& path, Codec codec) {
  if (format_for(path, codec)) return Status::Ok();
  return invalid_argument(path + ": --video-out must end in .ivf or .webm (AV1, VP9) or .mp4 " +
                          "(AV1, VP9, H.264); " + codec_name(codec) + " cannot go in '." +
                          extension_of(path) + "'");
}

StatusOr<std::unique_ptr<VideoFileWriter>> VideoFileWriter::open(const std::string& path,
                                                                 Codec codec, int width, int height,
                                                                 double fps) {
  IBRAC_RETURN_IF_ERROR(check_container(path, codec));
  const char* format = format_for(path, codec);
  if (!(fps > 0 && fps <= 1000)) return invalid_argument("fps must be in (0, 1000]");
  av_log_set_level(AV_LOG_QUIET);
  std::unique_ptr<VideoFileWriter> w(new VideoFileWriter(path, codec));
  State& s = *w->state_;
  const int alloc = avformat_alloc_output_context2(&s.fmt, nullptr, format, path.c_str());
  if (alloc < 0 || !s.fmt) return av::error(StatusCode::kInternal, path + ": no muxer", alloc);
  s.stream = avformat_new_stream(s.fmt, nullptr);
  if (!s.stream) return Status(StatusCode::kInternal, path + ": cannot add a stream");
  const AVRational rate = av_d2q(fps, 100000);
  s.frame_time = av_inv_q(rate);
  s.stream->time_base = s.frame_time;
  s.stream->avg_frame_rate = rate;
  s.stream->r_frame_rate = rate;
  AVCodecParameters* par = s.stream->codecpar;
  par->codec_type = AVMEDIA_TYPE_VIDEO;
  par->codec_id = codec_id(codec);
  par->width = width;
  par->height = height;
  par->format = AV_PIX_FMT_YUV420P;
  par->color_primaries = AVCOL_PRI_BT709;
  par->color_trc = AVCOL_TRC_BT709;
  par->color_space = AVCOL_SPC_BT709;
  par->color_range = AVCOL_RANGE_MPEG;
  par->chroma_location = AVCHROMA_LOC_LEFT;
  if (codec == Codec::kVp9) par->profile = 0;
  const int opened = avio_open(&s.fmt->pb, path.c_str(), AVIO_FLAG_WRITE);
  if (opened < 0) return av::error(StatusCode::kIo, path + ": cannot open for writing", opened);
  return w;
}

// MP4 and WebM want the codec's configuration (AV1 sequence header, H.264 SPS and PPS) in the
// header; our packets carry it in band, so it is taken from the first packet.
static Status extradata_from(const Packet& packet, AVCodecParameters* par) {
  if (par->codec_id == AV_CODEC_ID_VP9) return Status::Ok();
  const AVBitStreamFilter* filter = av_bsf_get_by_name("extract_extradata");
  if (!filter) return Status(StatusCode::kInternal, "libavcodec has no extract_extradata filter");
  AVBSFContext* bsf = nullptr;
  if (av_bsf_alloc(filter, &bsf) < 0)
    return Status(StatusCode::kInternal, "cannot allocate a bitstream filter");
  Status status = Status::Ok();
  avcodec_parameters_copy(bsf->par_in, par);
  AVPacket* pkt = av_packet_alloc();
  if (av_bsf_init(bsf) < 0 || !pkt ||
      av_new_packet(pkt, static_cast<int>(packet.data.size())) < 0) {
    status = Status(StatusCode::kInternal, "cannot start the extract_extradata filter");
  } else {
    std::memcpy(pkt->data, packet.data.data(), packet.data.size());
    if (av_bsf_send_packet(bsf, pkt) >= 0 && av_bsf_receive_packet(bsf, pkt) >= 0) {
      size_t size = 0;
      const uint8_t* side = av_packet_get_side_data(pkt, AV_PKT_DATA_NEW_EXTRADATA, &size);
      if (side && size > 0) {
        av_freep(&par->extradata);
        par->extradata = static_cast<uint8_t*>(av_mallocz(size + AV_INPUT_BUFFER_PADDING_SIZE));
        if (par->extradata) {
          std::memcpy(par->extradata, side, size);
          par->extradata_size = static_cast<int>(size);
        }
      }
    }
  }
  av_packet_free(&pkt);
  av_bsf_free(&bsf);
  return status;
}

Status VideoFileWriter::write(const Packet& packet, int64_t frame_index) {
  State& s = *state_;
  if (s.finished) return invalid_argument(path_ + ": write after finish");
  if (!s.header_written) {
    if (!packet.key) return invalid_argument(path_ + ": the first packet must be a key frame");
    IBRAC_RETURN_IF_ERROR(extradata_from(packet, s.stream->codecpar));
    const int h = avformat_write_header(s.fmt, nullptr);
    if (h < 0) return av::error(StatusCode::kIo, path_ + ": cannot write the header", h);
    s.header_written = true;
  }
  AVPacket* pkt = av_packet_alloc();
  if (!pkt || av_new_packet(pkt, static_cast<int>(packet.data.size())) < 0) {
    av_packet_free(&pkt);
    return Status(StatusCode::kInternal, "cannot allocate a packet");
  }
  std::memcpy(pkt->data, packet.data.data(), packet.data.size());
  pkt->pts = pkt->dts = frame_index;
  pkt->duration = 1;
  pkt->stream_index = s.stream->index;
  if (packet.key) pkt->flags |= AV_PKT_FLAG_KEY;
  av_packet_rescale_ts(pkt, s.frame_time, s.stream->time_base);
  const int err = av_interleaved_write_frame(s.fmt, pkt);
  av_packet_free(&pkt);
  if (err < 0) return av::error(StatusCode::kIo, path_ + ": write failed", err);
  return Status::Ok();
}

Status VideoFileWriter::finish() {
  State& s = *state_;
  if (s.finished) return Status::Ok();
  s.finished = true;
  if (!s.header_written) {
    const int h = avformat_write_header(s.fmt, nullptr);
    if (h < 0) return av::error(StatusCode::kIo, path_ + ": cannot write the header", h);
    s.header_written = true;
  }
  const int t = av_write_trailer(s.fmt);
  const int c = avio_closep(&s.fmt->pb);
  if (t < 0) return av::error(StatusCode::kIo, path_ + ": cannot write the trailer", t);
  if (c < 0) return av::error(StatusCode::kIo, path_ + ": close failed", c);
  return Status::Ok();
}

}  // namespace ibrac::video
