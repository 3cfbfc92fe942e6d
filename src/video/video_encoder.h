// VideoEncoder: the server's video codec through libavcodec, in the low-delay mode interactive
// streaming needs: one frame in, exactly one packet out at once, no B-frames, no look-ahead,
// a key frame exactly when asked (../shared/TOOLCHAIN.md says which encoders do that here):
// AV1 libaom-av1 (realtime, cpu-used 8, rate costs once a tile), VP9 libvpx-vp9 (realtime,
// cpu-used 8, row-mt), H.264 libx264 (veryfast, zerolatency, High profile). The pictures are
// converted with rgb_to_i420 and tagged BT.709 limited range (docs/video-stream.md section 6).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "base/image.h"
#include "base/status.h"
#include "video/video_codec.h"

namespace ibrac::video {

struct Packet {
  std::vector<uint8_t> data;
  bool key = false;
};

// Sizes the encoders accept: as the .ibrac stream (1 .. 8192 a side, at most 4096 x 4096
// pixels); H.264 4:2:0 also needs even sizes.
Status check_video_size(Codec codec, int width, int height);

// The crf when none is given (VideoEncoderConfig.crf = -1), per codec. AV1 32 was chosen on
// brainsmall (docs/results.md, "The video transports, native"): the median PSNR of today's
// IBRAC P-frames (39.2 dB) at a sixth of their bits; VP9 32 and H.264 23 are ffmpeg's own.
int default_crf(Codec codec);

struct VideoEncoderConfig {
  Codec codec = Codec::kAv1;
  int width = 0, height = 0;
  int crf = -1;             // the codec's own constant-quality scale; -1: default_crf(codec)
  int64_t max_bitrate = 0;  // bits/s, a cap on top of crf; 0: none
  int threads = 0;          // 0: the number of cores, at most 8
  double fps = 30;          // only for rate control and containers
};

class VideoEncoder {
 public:
  static StatusOr<std::unique_ptr<VideoEncoder>> create(const VideoEncoderConfig& config);
  ~VideoEncoder();
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  const VideoEncoderConfig& config() const { return config_; }
  // Encodes `frame` (the configured size) and returns its packet; `key_frame` forces a key
  // frame now (the first frame is always one).
  StatusOr<Packet> encode(const ColorImage& frame, bool key_frame);

 private:
  struct State;
  explicit VideoEncoder(const VideoEncoderConfig& config);
  VideoEncoderConfig config_;
  std::unique_ptr<State> state_;
};

}  // namespace ibrac::video
