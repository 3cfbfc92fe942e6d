// The video codecs of the video transports (docs/video-stream.md): their names on the command
// line, their ids in the stream, and the codec strings a browser's WebCodecs asks for.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "base/status.h"

namespace ibrac::video {

// The values are the video stream header's `codec` byte (docs/video-stream.md section 2).
enum class Codec : uint8_t { kAv1 = 1, kVp9 = 2, kH264 = 3 };

StatusOr<Codec> parse_codec(std::string_view name);  // "av1" | "vp9" | "h264"
const char* codec_name(Codec codec);                 // "av1" ...

// The WebCodecs codec string of what our encoders write at this size: AV1 main profile,
// VP9 profile 0, H.264 High profile (x264's), 8 bits, 4:2:0, with the level the size needs,
// e.g. for 512x512 "av01.0.01M.08", "vp09.00.30.08", "avc1.64001e".
std::string webcodecs_codec_string(Codec codec, int width, int height);

// The H.264 level_idc (e.g. 30 for level 3.0) the encoder writes for this size at 30 fps.
int h264_level_idc(int width, int height);

}  // namespace ibrac::video
