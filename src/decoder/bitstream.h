// The .ibrac bitstream, versions 1 and 2: record layouts and their parsers (docs/bitstream.md is
// the normative text; section numbers below refer to it). A stream is a sequence header followed by
// frame records; the WebSocket protocol carries the same records, one per message.
//
// Parsers take untrusted bytes. They check every field against the limits of section 7 before
// anything is allocated, and return a Status naming the field and its byte offset. The codes
// each returns are listed beside it (base/status.h); none returns kInvalidArgument, kNotFound,
// kIo or kCancelled.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "base/vec3.h"

namespace ibrac {

inline constexpr uint8_t kMagic[4] = {'I', 'B', 'R', 'C'};
// The version encoders write; decoders read kOldestBitstreamVersion up to it (section 10).
inline constexpr uint16_t kBitstreamVersion = 2;
inline constexpr uint16_t kOldestBitstreamVersion = 1;
inline constexpr size_t kSequenceHeaderSize = 80;  // section 2
inline constexpr size_t kFrameFixedSize = 120;     // section 3.1, body without refs/payload/crc
inline constexpr int kMaxDimension = 8192;         // section 7
// The pixel count decoders hold by default (section 7); encoders refuse to write more, so that
// every stream they write is one the project's decoders read.
inline constexpr uint64_t kDefaultMaxDecodePixels = 4096ull * 4096ull;
inline constexpr int kMaxReferences = 8;
inline constexpr uint8_t kNoSlot = 0xFF;

enum class FrameType : uint8_t { kIntra = 1, kPredicted = 2 };

// "I" or "P": the one spelling of a frame type in stats files, `ibrac info`, logs and the
// server's frame messages.
constexpr const char* frame_type_name(FrameType t) {
  return t == FrameType::kIntra ? "I" : "P";
}

// Section 2.
struct SequenceHeader {
  uint16_t version = kBitstreamVersion;  // what parse_sequence_header() read; writers write theirs
  int width = 0, height = 0;
  Aabb bounds;
  Rgb8 background;
  double tolerance = 0.0;
  int max_references = 1;
  int depth_bits = 16;  // section 4.1
  int near = 0;         // section 5.5: colors within +-near of the truth; 0 (lossless) in version 1
  // Section 6.9: the magnification limit in 1/64ths, 64..255, or 0 (off; always in version 1).
  int magnification = 0;
};

// Section 3.2: a frame names a reference by slot and by the frame number it expects there.
struct ReferenceName {
  uint8_t slot = 0;
  uint32_t frame_number = 0;
};

// Section 3.
struct FrameHeader {
  FrameType type = FrameType::kIntra;
  bool store = false;   // the decoded frame becomes the reference in store_slot
  bool exact = false;   // version 2, flag bit 2: this frame's colors are lossless whatever `near`
  bool hidden = false;  // version 2, flag bit 1: stored, never displayed (section 3.4)
  // Version 2, flag bit 3: the payload ends with the view-dependent plane (section 5.6); only
  // with `store`.
  bool view_dependent = false;
  uint8_t store_slot = kNoSlot;
  uint32_t frame_number = 0;
  Camera camera;  // width and height from the sequence header
  std::vector<ReferenceName> references;
  std::span<const uint8_t> payload;
};

std::vector<uint8_t> write_sequence_header(const SequenceHeader& h);
// Section 2. Returns
//   kOk: *out holds the header;
//   kCorrupt: fewer than 80 bytes, wrong magic, header_size or checksum, empty or non-finite
//     bounds, depth_bits outside 8..16, tolerance outside (0, 1], reserved bytes not zero
//     (in version 1 byte 74, `near` in version 2, is reserved);
//   kUnsupported: a version outside kOldestBitstreamVersion..kBitstreamVersion;
//   kLimit: width or height outside 1..8192, max_references outside 1..8, near above kMaxNear;
//   kCorrupt also for a magnification limit (byte 75, version 2) of 1..63, below 1.
// *out is written only on kOk.
Status parse_sequence_header(std::span<const uint8_t> bytes, SequenceHeader* out);

// `record` is one whole frame record (its 4-byte size field included); `offset` is where it
// starts in the stream. out->payload points into `record`. Returns
//   kOk;
//   kCorrupt: the size field disagrees with the record, a bad checksum, an unknown frame type,
//     reserved flags, an invalid slot or reference count, a camera that is not finite and
//     orthonormal, a payload size that does not match (section 3.3, in that order); in
//     version 2 also `hidden` without `store` and a slot named twice;
//   kUnsupported: in a version-1 stream, a P-frame with more than one reference.
// *out is written only on kOk.
Status parse_frame_record(std::span<const uint8_t> record, uint64_t offset,
                          const SequenceHeader& seq, FrameHeader* out);
// Builds a frame record around `payload`.
std::vector<uint8_t> write_frame_record(const FrameHeader& h, std::span<const uint8_t> payload);

// The largest frame record a conforming encoder can produce for this header (section 7).
uint64_t max_frame_record_size(const SequenceHeader& seq);

// Splits a whole .ibrac file into frame records without trusting it (section 8). A size field
// that runs past the end or past max_frame_record_size is reported, and the split resumes at the
// next offset where a record with a valid checksum starts. Returns parse_sequence_header()'s
// codes for the header; damage after it is not an error but out->damage (each kCorrupt).
struct RecordSpan {
  uint64_t offset;
  std::span<const uint8_t> bytes;
};
struct StreamIndex {
  SequenceHeader header;
  std::vector<RecordSpan> frames;
  std::vector<Status> damage;  // what was skipped, with offsets
};
Status index_stream(std::span<const uint8_t> file, StreamIndex* out);

}  // namespace ibrac
