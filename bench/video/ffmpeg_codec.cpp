// The external video codecs, through Debian's ffmpeg command-line tools: the raw rgb24 frames
// are piped into an encoder that writes a raw elementary stream (so the file size is the
// stream's size, headers included, with no container around it), the stream is decoded back to
// rgb24 through a pipe, and ffprobe reports the size and type of each frame.
//
// Every codec is fed 4:2:0 YUV (what video streaming sends) unless its setting says otherwise;
// the RGB to YUV conversion and back is ffmpeg's default (BT.601, limited range) on both sides,
// and its loss is part of the codec's figure, as it is for a viewer. The low-delay codecs of
// the rate-distortion benchmark use the video transports' colour instead (BT.709, limited
// range), converted by the caller's functions when it gives them (FfmpegOptions).
#include <sys/wait.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "video_codec.h"

namespace ibrac::video {
namespace {

using Clock = std::chrono::steady_clock;

// Frames go through the pipes as their pixel arrays: rgb24 is exactly Rgb8 packed.
static_assert(sizeof(Rgb8) == 3, "Rgb8 must be packed rgb24");

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The last non-empty line of a log file, for error messages.
std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? "(no message)" : last;
}

Status exit_status(int rc, const std::string& what, const std::string& log) {
  if (rc == -1) return io_error(what + ": could not run the command");
  if (WIFEXITED(rc) && WEXITSTATUS(rc) == 0) return Status::Ok();
  return io_error(what + " failed (status " + std::to_string(rc) + "): " + last_line(log));
}

struct FfmpegSetting {
  std::string encoder;  // ffmpeg's encoder name
  std::string label;    // the setting as the tables show it
  std::string args;     // encoder options
  std::string pix_fmt;  // what the encoder is fed
  std::string muxer;    // a raw elementary-stream muxer
  std::string demuxer;  // its reading side
  std::string ext;
  // AV1 puts hidden frames (alt-refs) into the temporal unit of a shown frame and its decoder
  // does not report packet sizes; there, a frame's bytes are its temporal unit's.
  bool per_packet = false;
  // BT.709 limited range in and out (the video transports' colour), tagged in the stream.
  bool bt709 = false;
};

class FfmpegCodec : public VideoCodec {
 public:
  FfmpegCodec(FfmpegSetting s, FfmpegOptions o) : s_(std::move(s)), o_(std::move(o)) {}
  std::string name() const override { return name_.empty() ? s_.encoder : name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  std::string setting() const override { return s_.label; }

  StatusOr<CodingReport> run(const Sequence& seq, const FrameSink& sink) override {
    std::string stem = s_.encoder + "_" + s_.label;
    for (char& c : stem)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    const std::string base = o_.work_dir + "/" + stem;
    const std::string file = base + "." + s_.ext, log = base + ".log";
    const std::string size = std::to_string(seq.width) + "x" + std::to_string(seq.height);
    const std::string threads = std::to_string(o_.threads);
    CodingReport rep;
    // The pipes carry rgb24, or yuv420p converted by the caller (FfmpegOptions).
    const bool yuv_pipes = s_.bt709 && o_.to_yuv420 && o_.from_yuv420;
    const std::string tags =
        " -color_primaries bt709 -color_trc bt709 -colorspace bt709 -color_range tv";
    std::string in_fmt = "rgb24", enc_filter, dec_filter, out_fmt = "rgb24";
    if (yuv_pipes) {
      in_fmt = "yuv420p" + tags;
      enc_filter = tags;
      out_fmt = "yuv420p";
    } else if (s_.bt709) {
      enc_filter = " -vf scale=out_color_matrix=bt709:out_range=tv" + tags;
      dec_filter = " -vf scale=in_color_matrix=bt709:in_range=tv";
    }

    // Encode: the frames come from memory, so the time is the encoder's alone.
    const std::string enc_cmd = "ffmpeg -hide_banner -loglevel error -y -f rawvideo -pix_fmt " +
                                in_fmt + " -video_size " + size + " -framerate 30 -i - -an -c:v " +
                                s_.encoder + " " + s_.args + enc_filter + " -pix_fmt " +
                                s_.pix_fmt + " -threads " + threads + " -f " + s_.muxer + " " +
                                quote(file) + " 2>" + quote(log);
    const auto t0 = Clock::now();
    FILE* enc = popen(enc_cmd.c_str(), "w");
    if (!enc) return io_error("cannot start ffmpeg for " + stem);
    bool wrote = true;
    std::vector<uint8_t> planes;
    for (const ColorImage& f : seq.frames) {
      if (!wrote) break;
      if (yuv_pipes) {
        o_.to_yuv420(f, &planes);
        wrote = std::fwrite(planes.data(), 1, planes.size(), enc) == planes.size();
      } else {
        wrote = std::fwrite(f.pixels.data(), sizeof(Rgb8), f.pixels.size(), enc) == f.pixels.size();
      }
    }
    IBRAC_RETURN_IF_ERROR(exit_status(pclose(enc), "ffmpeg encode " + stem, log));
    if (!wrote)
      return io_error("ffmpeg encode " + stem + ": the pipe closed early: " + last_line(log));
    rep.encode_seconds = seconds_since(t0);
    rep.server_seconds = seq.render_seconds + rep.encode_seconds;
    std::error_code ec;
    rep.total_bytes = std::filesystem::file_size(file, ec);
    if (ec) return io_error(file + ": " + ec.message());

    // Decode back to rgb24, frame by frame, straight into the judge.
    const std::string dec_cmd = "ffmpeg -hide_banner -nostdin -loglevel error -threads " + threads +
                                " -f " + s_.demuxer + " -i " + quote(file) + dec_filter +
                                " -fps_mode passthrough -f rawvideo -pix_fmt " + out_fmt +
                                " - 2>>" + quote(log);
    const auto t1 = Clock::now();
    FILE* dec = popen(dec_cmd.c_str(), "r");
    if (!dec) return io_error("cannot start ffmpeg to decode " + file);
    ColorImage img(seq.width, seq.height);
    const size_t chroma = static_cast<size_t>((seq.width + 1) / 2) * ((seq.height + 1) / 2);
    planes.resize(static_cast<size_t>(seq.width) * seq.height + 2 * chroma);
    size_t n = 0;
    Status judged;
    auto read_frame = [&] {
      if (!yuv_pipes)
        return std::fread(img.pixels.data(), sizeof(Rgb8), img.pixels.size(), dec) ==
               img.pixels.size();
      if (std::fread(planes.data(), 1, planes.size(), dec) != planes.size()) return false;
      o_.from_yuv420(planes, &img);
      return true;
    };
    // The decoder's steady rate: from the first frame out to the last, the judge's own time
    // taken out, scaled to every frame; ffmpeg's start-up (a large share of a short run on a
    // busy machine) is not what a client pays per frame.
    Clock::time_point first = t1;
    double judging = 0;
    while (read_frame()) {
      if (n == 0) first = Clock::now();
      const auto tj = Clock::now();
      if (n < seq.frames.size() && judged.ok()) judged = sink(n, img);
      if (n > 0) judging += seconds_since(tj);
      ++n;
    }
    const double steady = seconds_since(first) - judging;
    IBRAC_RETURN_IF_ERROR(exit_status(pclose(dec), "ffmpeg decode " + stem, log));
    rep.decode_seconds = n > 1 ? steady * n / (n - 1) : seconds_since(t1);
    IBRAC_RETURN_IF_ERROR(judged);
    if (n != seq.frames.size())
      return corrupt(file + ": decoded " + std::to_string(n) + " frames, expected " +
                     std::to_string(seq.frames.size()));

    IBRAC_RETURN_IF_ERROR(probe_frames(file, log, seq.frames.size(), &rep));
    // What the file holds beyond the codec's packets (IVF's headers for VP9, AV1's temporal
    // delimiters in the OBU stream) is counted in total_bytes and named as framing, as the
    // project's record framing is: a video record carries the packet alone.
    if (s_.per_packet && !rep.frame_bytes.empty()) {
      size_t packets = 0;
      for (size_t b : rep.frame_bytes) packets += b;
      if (packets <= rep.total_bytes) rep.framing_bytes = rep.total_bytes - packets;
    }
    if (!o_.keep_files) std::filesystem::remove(file, ec);
    return rep;
  }

 private:
  // Per displayed frame: the size of the packet it came from and its picture type.
  Status probe_frames(const std::string& file, const std::string& log, size_t frames,
                      CodingReport* rep) const {
    const std::string what = s_.per_packet ? "-show_packets -show_entries packet=size,flags"
                                           : "-show_frames -show_entries frame=pkt_size,pict_type";
    const std::string cmd = "ffprobe -v error -f " + s_.demuxer + " -select_streams v:0 " + what +
                            " -of csv=p=0 " + quote(file) + " 2>>" + quote(log);
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return io_error("cannot start ffprobe for " + file);
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) {
      // Fields come in ffprobe's own order, side data after them; tell them apart by their looks:
      // a size is all digits, a picture type one letter, packet flags "K_" or "__".
      std::stringstream line(buf);
      std::string field;
      long bytes = -1;
      char type = '?';
      while (std::getline(line, field, ',')) {
        while (!field.empty() && std::isspace(static_cast<unsigned char>(field.back())))
          field.pop_back();
        if (field.empty()) continue;
        if (bytes < 0 && field.find_first_not_of("0123456789") == std::string::npos) {
          bytes = std::stol(field);
        } else if (s_.per_packet && field.size() >= 2 && (field[0] == 'K' || field[0] == '_') &&
                   field.find_first_not_of("KD_") == std::string::npos) {
          type = field[0] == 'K' ? 'I' : 'P';
        } else if (!s_.per_packet && field.size() == 1 &&
                   std::isalpha(static_cast<unsigned char>(field[0]))) {
          type = field[0];
        }
      }
      if (bytes < 0) continue;
      rep->frame_bytes.push_back(static_cast<size_t>(bytes));
      rep->frame_types.push_back(type);
    }
    IBRAC_RETURN_IF_ERROR(exit_status(pclose(p), "ffprobe " + file, log));
    if (rep->frame_bytes.size() != frames) {
      // Per-frame figures that do not line up with the frames are worse than none.
      rep->frame_bytes.clear();
      rep->frame_types.clear();
    }
    return Status::Ok();
  }

  FfmpegSetting s_;
  FfmpegOptions o_;
  std::string name_;
};

}  // namespace

std::vector<std::unique_ptr<VideoCodec>> make_ffmpeg_codecs(const FfmpegOptions& options) {
  const std::string y420 = "yuv420p";
  // Each codec at its own defaults (GOP, B-frames) unless the label says otherwise.
  std::vector<FfmpegSetting> settings = {
      // MPEG-2, the paper's Fig. 6 baseline: fixed quantizer, GOP 12, no B-frames.
      {"mpeg2video", "q2", "-q:v 2", y420, "mpeg2video", "mpegvideo", "m2v"},
      {"mpeg2video", "q5", "-q:v 5", y420, "mpeg2video", "mpegvideo", "m2v"},
      {"mpeg2video", "q10", "-q:v 10", y420, "mpeg2video", "mpegvideo", "m2v"},
      // H.264: x264's defaults (GOP 250, 3 B-frames, lookahead) ...
      {"libx264", "crf18 medium", "-preset medium -crf 18", y420, "h264", "h264", "h264"},
      {"libx264", "crf23 medium", "-preset medium -crf 23", y420, "h264", "h264", "h264"},
      {"libx264", "crf28 medium", "-preset medium -crf 28", y420, "h264", "h264", "h264"},
      // ... and as interactive streaming runs it: no B-frames, no lookahead, no frame delay.
      {"libx264", "crf18 zerolatency", "-preset medium -tune zerolatency -crf 18", y420, "h264",
       "h264", "h264"},
      {"libx264", "crf23 zerolatency", "-preset medium -tune zerolatency -crf 23", y420, "h264",
       "h264", "h264"},
      {"libx264", "crf28 zerolatency", "-preset medium -tune zerolatency -crf 28", y420, "h264",
       "h264", "h264"},
      // Ceilings: full chroma, and lossless coding of the 4:2:0 frames (the conversion alone).
      {"libx264", "crf23 medium 4:4:4", "-preset medium -crf 23", "yuv444p", "h264", "h264",
       "h264"},
      {"libx264", "qp0 lossless 4:2:0", "-preset medium -qp 0", y420, "h264", "h264", "h264"},
      // H.265.
      {"libx265", "crf18 medium", "-preset medium -crf 18 -x265-params log-level=error", y420,
       "hevc", "hevc", "hevc"},
      {"libx265", "crf23 medium", "-preset medium -crf 23 -x265-params log-level=error", y420,
       "hevc", "hevc", "hevc"},
      {"libx265", "crf28 medium", "-preset medium -crf 28 -x265-params log-level=error", y420,
       "hevc", "hevc", "hevc"},
      {"libx265", "crf23 zerolatency",
       "-preset medium -tune zerolatency -crf 23 -x265-params log-level=error", y420, "hevc",
       "hevc", "hevc"},
      // AV1 (SVT-AV1, preset 8: its speed for live coding on a CPU).
      {"libsvtav1", "crf30 preset8", "-preset 8 -crf 30", y420, "obu", "obu", "obu", true},
      {"libsvtav1", "crf40 preset8", "-preset 8 -crf 40", y420, "obu", "obu", "obu", true},
  };
  std::vector<std::unique_ptr<VideoCodec>> out;
  for (FfmpegSetting& s : settings)
    out.push_back(std::make_unique<FfmpegCodec>(std::move(s), options));
  return out;
}

std::unique_ptr<VideoCodec> make_lowdelay_ffmpeg_codec(const FfmpegOptions& options,
                                                       LowDelayEncoder encoder, std::string name,
                                                       int quality) {
  const std::string q = std::to_string(quality);
  // One key frame at the start and none after (the transports send one only on request), no
  // B-frames: -g beyond any path's length, -bf 0.
  const std::string low_delay = " -g 100000 -bf 0";
  FfmpegSetting s;
  s.pix_fmt = "yuv420p";
  s.bt709 = true;
  switch (encoder) {
    case LowDelayEncoder::kSvtAv1:
      s = {"libsvtav1",
           "crf" + q + " preset10 low-delay",
           "-preset 10 -crf " + q + " -svtav1-params pred-struct=1:lookahead=0" + low_delay,
           s.pix_fmt,
           "obu",
           "obu",
           "obu",
           true,
           true};
      break;
    case LowDelayEncoder::kX265:
      s = {"libx265",
           "crf" + q + " medium zerolatency",
           "-preset medium -tune zerolatency -crf " + q + " -x265-params log-level=error" +
               low_delay,
           s.pix_fmt,
           "hevc",
           "hevc",
           "hevc",
           false,
           true};
      break;
    case LowDelayEncoder::kMpeg2:
      s = {"mpeg2video",
           "q" + q + " no B",
           "-q:v " + q + low_delay,
           s.pix_fmt,
           "mpeg2video",
           "mpegvideo",
           "m2v",
           false,
           true};
      break;
    case LowDelayEncoder::kLibaom:
      s = {"libaom-av1",
           "crf" + q + " realtime cpu8",
           "-usage realtime -cpu-used 8 -lag-in-frames 0 -crf " + q + " -b:v 0" + low_delay,
           s.pix_fmt,
           "obu",
           "obu",
           "obu",
           true,
           true};
      break;
    case LowDelayEncoder::kLibvpx:
      s = {"libvpx-vp9",
           "crf" + q + " realtime cpu8",
           "-deadline realtime -cpu-used 8 -lag-in-frames 0 -row-mt 1 -crf " + q + " -b:v 0" +
               low_delay,
           s.pix_fmt,
           "ivf",
           "ivf",
           "ivf",
           true,
           true};
      break;
    case LowDelayEncoder::kX264:
      s = {"libx264",
           "crf" + q + " veryfast zerolatency",
           "-preset veryfast -tune zerolatency -crf " + q + low_delay,
           s.pix_fmt,
           "h264",
           "h264",
           "h264",
           false,
           true};
      break;
  }
  auto codec = std::make_unique<FfmpegCodec>(std::move(s), options);
  codec->set_name(std::move(name));
  return codec;
}

}  // namespace ibrac::video
