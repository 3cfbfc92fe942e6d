// The video stream ("IBRV", docs/video-stream.md is the normative text; section numbers below
// refer to it): the file `ibrac encode --transport av1|vp9|h264` writes and `ibrac serve` sends
// in a video transport. The same 80-byte header discipline as the .ibrac stream
// (record_framing.h), then compact records of its own (section 3: kind, flags, LEB128 frame
// number and payload size, CRC-32) of three kinds: `video` (one codec packet, no camera),
// `preview depth` (a reference's camera and its depth codes, maybe downsampled, code_depth())
// and `exact` (a camera and a lossless I-frame payload of a full render, shown as it is).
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
inline constexpr uint16_t kVideoStreamVersion = 2;

// Section 2, `codec`.
enum class VideoCodecId : uint8_t { kAv1 = 1, kVp9 = 2, kH264 = 3 };
// Section 2, `color`: 1 = BT.709 primaries, transfer and matrix, limited ("MPEG") range,
// 4:2:0 chroma; the only value of version 1.
inline constexpr uint8_t kColorBt709Limited = 1;

// Section 3.
enum class VideoRecordType : uint8_t { kExact = 1, kVideo = 3, kPreviewDepth = 4 };
inline constexpr uint8_t kVideoKeyFlag = 0x02;  // flags bit 1 of a `video` record
// Section 3: a LEB128 field has at most this many bytes (32-bit values).
inline constexpr int kMaxLeb128Bytes = 5;

// Section 4.2: how a `preview depth` record's codes were reduced. `scale` s: one code per s x s
// block (ceil(w/s) x ceil(h/s) codes); `dropped_bits` k: the low bits of each code left out.
// The encoders' default scale (`--preview-scale`), picked by measurement with the default
// spacing (kDefaultPreviewSpacing): docs/results.md, "Preview depth: what a drag needs". A
// preview's quality falls faster with its distance from the reference (about 1.5 dB a degree
// up to 6 degrees) than with its scale (scale 8 is 2.3-2.6 dB below scale 2 from 2 to 30
// degrees), so frequent coarse depth gives a drag a better preview per byte than rare fine
// depth; scale 8 costs 409 bytes a record on brainsmall at 512x512, scale 2 2348.
inline constexpr int kDefaultPreviewScale = 8;
// The encoders' default number of depth bits a preview depth record keeps (dropped_bits =
// depth_bits - this, `--preview-drop-bits`): 8 bits of inverse depth over the scene's range cost
// the preview nothing measurable (docs/results.md, "Preview depth").
inline constexpr int kDefaultPreviewKeptBits = 8;

struct PreviewDepthFormat {
  int scale = 1;         // 1, 2, 4 or 8
  int dropped_bits = 0;  // 0 .. depth_bits - 8
  bool operator==(const PreviewDepthFormat&) const = default;
};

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
  // `exact` and `preview depth` only (a `video` record carries none, section 4.1); width and
  // height from the sequence header.
  Camera camera;
  PreviewDepthFormat depth_format;  // `preview depth` only
  std::span<const uint8_t> payload;
};

// True when `bytes` start with the video stream's magic (what `ibrac decode` dispatches on).
bool is_video_stream(std::span<const uint8_t> bytes);
const char* video_codec_id_name(VideoCodecId codec);       // "av1", "vp9", "h264"
const char* video_record_type_name(VideoRecordType type);  // "exact", "video", "preview depth"

std::vector<uint8_t> write_video_sequence_header(const VideoSequenceHeader& h);
Status parse_video_sequence_header(std::span<const uint8_t> bytes, VideoSequenceHeader* out);

// Section 3: reads the record that starts at bytes[0] (more may follow: the rest of a stream or
// message), checking every field in the order of section 3.2 before it is used; *size gets the
// record's length. `offset` is bytes[0]'s place in the stream, for messages, which name the
// field and its byte offset. out->payload points into `bytes`.
Status read_video_record(std::span<const uint8_t> bytes, uint64_t offset,
                         const VideoSequenceHeader& seq, VideoRecord* out, size_t* size);
// The same for exactly one whole record (nothing may follow it).
Status parse_video_record(std::span<const uint8_t> record, uint64_t offset,
                          const VideoSequenceHeader& seq, VideoRecord* out);
std::vector<uint8_t> write_video_record(const VideoRecord& r, std::span<const uint8_t> payload);

// Section 5: the largest payload a conforming encoder writes (checked as payload_size is read).
uint64_t max_video_payload_size(const VideoSequenceHeader& seq);

// Section 3.1: unsigned LEB128 (7 bits a byte, least significant first, bit 7 = more follows).
void put_leb128(std::vector<uint8_t>& b, uint32_t v);

// Splits a whole video stream file into records without trusting it (section 5). A record whose
// fields hold but whose checksum does not is listed (parse_video_record reports it) and the split
// resumes at the next plausible record after its start.
struct VideoStreamIndex {
  VideoSequenceHeader header;
  std::vector<RecordSpan> records;
  std::vector<Status> damage;  // what was skipped, with offsets
};
Status index_video_stream(std::span<const uint8_t> file, VideoStreamIndex* out);

// Section 4.2: the depth codes of a `preview depth` record, restored to the header's depth_bits
// and upsampled (nearest) to width * height (0 = background). `where` names the record in
// messages.
Status decode_preview_depth(const VideoSequenceHeader& seq, const PreviewDepthFormat& format,
                            std::span<const uint8_t> payload, const std::string& where,
                            std::vector<uint16_t>* depth_codes);
// Section 4.2: the size of the coded depth image, and a reduced code's value at full depth_bits.
int preview_depth_width(const VideoSequenceHeader& seq, const PreviewDepthFormat& format);
int preview_depth_height(const VideoSequenceHeader& seq, const PreviewDepthFormat& format);
uint32_t preview_depth_max_code(const VideoSequenceHeader& seq, const PreviewDepthFormat& format);
uint16_t restore_preview_depth_code(uint32_t reduced, const VideoSequenceHeader& seq,
                                    const PreviewDepthFormat& format);
// Section 4.3: the lossless colour and depth codes of an `exact` record.
Status decode_exact_frame(const VideoSequenceHeader& seq, std::span<const uint8_t> payload,
                          const std::string& where, ColorImage* color,
                          std::vector<uint16_t>* depth_codes);

}  // namespace ibrac
