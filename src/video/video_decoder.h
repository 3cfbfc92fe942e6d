// VideoDecoder: the native decoder of the video transports (libdav1d for AV1, libavcodec's vp9
// and h264), one packet in and one picture out, used for the server's own check of what a
// client shows (the hash), for PSNR and for `ibrac decode`. Packets are untrusted: a damaged
// one gives an error, and after an error the decoder refuses pictures until the next key frame
// decodes, as a browser client does (it then asks for a key frame).
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "base/status.h"
#include "video/i420.h"
#include "video/video_codec.h"

namespace ibrac::video {

class VideoDecoder {
 public:
  // Refuses sizes out of the limits (check_video_size, video_encoder.h).
  static StatusOr<std::unique_ptr<VideoDecoder>> create(Codec codec, int width, int height);
  ~VideoDecoder();
  VideoDecoder(const VideoDecoder&) = delete;
  VideoDecoder& operator=(const VideoDecoder&) = delete;

  StatusOr<I420Image> decode(std::span<const uint8_t> packet);
  // A packet was lost before it reached the decoder (a damaged record): later pictures would
  // be predicted from one it never saw, so it refuses them until the next key frame.
  void packet_lost();

 private:
  struct State;
  VideoDecoder(Codec codec, int width, int height);
  Codec codec_;
  int width_, height_;
  bool need_key_ = true;  // nothing decoded yet, or the last packet was damaged
  std::unique_ptr<State> state_;
};

}  // namespace ibrac::video
