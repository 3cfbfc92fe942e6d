#include "video/video_codec.h"

#include <cstdio>

namespace ibrac::video {
namespace {

struct Level {
  uint64_t max_pixels;  // the level's largest picture
  int id;               // how the codec string spells it
};

// AV1 annex A.3 (MaxPicSize), seq_level_idx: 2.0 = 0, 2.1 = 1, 3.0 = 4, 3.1 = 5, 4.0 = 8,
// 5.0 = 12, 6.0 = 16.
constexpr Level kAv1Levels[] = {{147456, 0},  {278784, 1},   {665856, 4},   {1065024, 5},
                                {2359296, 8}, {8912896, 12}, {35651584, 16}};
// VP9 levels (webmproject.org/vp9/levels), picture size limits.
constexpr Level kVp9Levels[] = {{36864, 10},   {73728, 11},   {122880, 20},
                                {245760, 21},  {552960, 30},  {983040, 31},
                                {2228224, 40}, {8912896, 50}, {35651584, 60}};
// H.264 table A-1, MaxFS in 16x16 macroblocks.
constexpr Level kH264Levels[] = {{1620, 30}, {3600, 31},  {5120, 32},  {8192, 40},
                                 {8704, 42}, {22080, 50}, {36864, 51}, {139264, 60}};

template <size_t N>
int level_for(const Level (&levels)[N], uint64_t size) {
  for (const Level& l : levels)
    if (size <= l.max_pixels) return l.id;
  return levels[N - 1].id;
}

}  // namespace

StatusOr<Codec> parse_codec(std::string_view name) {
  if (name == "av1") return Codec::kAv1;
  if (name == "vp9") return Codec::kVp9;
  if (name == "h264") return Codec::kH264;
  return invalid_argument("unknown video codec '" + std::string(name) +
                          "' (expected av1, vp9 or h264)");
}

const char* codec_name(Codec codec) {
  switch (codec) {
    case Codec::kAv1:
      return "av1";
    case Codec::kVp9:
      return "vp9";
    case Codec::kH264:
      return "h264";
  }
  return "unknown";
}

int h264_level_idc(int width, int height) {
  const uint64_t mbs = static_cast<uint64_t>((width + 15) / 16) * ((height + 15) / 16);
  return level_for(kH264Levels, mbs);
}

std::string webcodecs_codec_string(Codec codec, int width, int height) {
  const uint64_t pixels = static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  char buf[32];
  switch (codec) {
    case Codec::kAv1:
      std::snprintf(buf, sizeof buf, "av01.0.%02dM.08", level_for(kAv1Levels, pixels));
      break;
    case Codec::kVp9:
      std::snprintf(buf, sizeof buf, "vp09.00.%02d.08", level_for(kVp9Levels, pixels));
      break;
    case Codec::kH264:
      std::snprintf(buf, sizeof buf, "avc1.6400%02x", h264_level_idc(width, height));
      break;
  }
  return buf;
}

}  // namespace ibrac::video
