// VideoFileWriter: the video packets alone in a container players and ffmpeg open
// (`ibrac encode --video-out`): .ivf (AV1, VP9), .webm (AV1, VP9), .mp4 (all three), chosen by
// the file's extension, through libavformat.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "base/status.h"
#include "video/video_codec.h"
#include "video/video_encoder.h"

namespace ibrac::video {

class VideoFileWriter {
 public:
  // The check of open() that needs no file: the extension fits the codec.
  static Status check_container(const std::string& path, Codec codec);
  static StatusOr<std::unique_ptr<VideoFileWriter>> open(const std::string& path, Codec codec,
                                                         int width, int height, double fps);
  ~VideoFileWriter();
  VideoFileWriter(const VideoFileWriter&) = delete;
  VideoFileWriter& operator=(const VideoFileWriter&) = delete;

  // Packets in order; frame_index is the frame's display time in frames.
  Status write(const Packet& packet, int64_t frame_index);
  // Writes the trailer and closes the file; the file is not complete before.
  Status finish();

 private:
  struct State;
  VideoFileWriter(std::string path, Codec codec);
  std::string path_;
  Codec codec_;
  std::unique_ptr<State> state_;
};

}  // namespace ibrac::video
