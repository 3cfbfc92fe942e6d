// The video stream ("IBRV", docs/video-stream.md is the normative text; section numbers below
// refer to it): the file `ibrac encode --transport av1|vp9|h264` writes and `ibrac serve` sends
// in a video transport. The same 80-byte header discipline and the same frame records as the
// .ibrac stream (record_framing.h), with three record types: `video` (one codec packet),
// `preview depth` (a reference's depth codes, code_depth()) and `exact` (a lossless I-frame
// payload of a full render, shown as it is).
//
// Standard library only: the WebAssembly decoder parses these records too; the codec packets
// themselves go to the browser's WebCodecs or to src/video/ natively.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "base/vec3.h"
#include "decoder/bitstream.h"

namespace ibrac {

inline constexpr uint8_t kVideoMagic[4] = {'I', 'B', 'R', 'V'};
inline constexpr uint16_t kVideoStreamVersion = 1;

// Section 2, `codec`.
enum class VideoCodecId : uint8_t { kAv1 = 1, kVp9 = 2, kH264 = 3 };
// Section 2, `color`: 1 = BT.709 primaries, transfer and matrix, limited ("MPEG") range,
// 4:2:0 chroma; the only value of version 1.
inline constexpr uint8_t kColorBt709Limited = 1;

// Section 3.
enum class VideoRecordType : uint8_t { kExact = 1, kVideo = 3, kPreviewDepth = 4 };
inline constexpr uint8_t kVideoKeyFlag = 0x02;  // flags bit 1 of a `video` record

struct VideoSequenceHeader {
  int width = 0, height = 0;
  Aabb bounds;
  Rgb8 background;
  int depth_bits = 12;
  VideoCodecId codec = VideoCodecId::kAv1;
  uint8_t color = kColorBt709Limited;
};

struct VideoRecord {
  VideoRecordType type = VideoRecordType::kVideo;
  bool key = false;  // `video` only: the packet is a key frame
  uint32_t frame_number = 0;
  Camera camera;  // width and height from the sequence header
  std::span<const uint8_t> payload;
};

// True when `bytes` start with the video stream's magic (what `ibrac decode` dispatches on).
bool is_video_stream(std::span<const uint8_t> bytes);
const char* video_codec_id_name(VideoCodecId codec);       // "av1", "vp9", "h264"
const char* video_record_type_name(VideoRecordType type);  // "exact", "video", "preview depth"

std::vector<uint8_t> write_video_sequence_header(const VideoSequenceHeader& h);
Status parse_video_sequence_header(std::span<const uint8_t> bytes, VideoSequenceHeader* out);

// `record` is one whole record (its size field included), `offset` its place in the stream.
// out->payload points into `record`.
Status parse_video_record(std::span<const uint8_t> record, uint64_t offset,
                          const VideoSequenceHeader& seq, VideoRecord* out);
std::vector<uint8_t> write_video_record(const VideoRecord& r, std::span<const uint8_t> payload);

// Section 5: the largest record a conforming encoder writes.
uint64_t max_video_record_size(const VideoSequenceHeader& seq);

// Splits a whole video stream file into records without trusting it (as bitstream.md 8).
struct VideoStreamIndex {
  VideoSequenceHeader header;
  std::vector<RecordSpan> records;
  std::vector<Status> damage;  // what was skipped, with offsets
};
Status index_video_stream(std::span<const uint8_t> file, VideoStreamIndex* out);

// Section 4.2: the depth codes of a `preview depth` record (width * height, 0 = background).
// `where` names the record in messages.
Status decode_preview_depth(const VideoSequenceHeader& seq, std::span<const uint8_t> payload,
                            const std::string& where, std::vector<uint16_t>* depth_codes);
// Section 4.3: the lossless colour and depth codes of an `exact` record.
Status decode_exact_frame(const VideoSequenceHeader& seq, std::span<const uint8_t> payload,
                          const std::string& where, ColorImage* color,
                          std::vector<uint16_t>* depth_codes);

}  // namespace ibrac
