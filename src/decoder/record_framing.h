// The framing both stream formats share: the common part of the 80-byte sequence header
// (bitstream.md section 2, bytes 0..63), the frame record around a payload (section 3.1 and the
// validation order of 3.3) and the untrusting split of a whole file into records (section 8).
// bitstream.cpp (.ibrac, "IBRC") and video_stream.cpp (video streams, "IBRV",
// docs/video-stream.md) differ only in their magic, the header's bytes 64..75 and which frame
// types, flags and slots they accept; everything else is this one implementation.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "base/vec3.h"
#include "decoder/bitstream.h"
#include "decoder/byte_reader.h"
#include "decoder/little_endian.h"

namespace ibrac::framing {

// Bytes 8..63 of a sequence header.
struct HeaderCommon {
  int width = 0, height = 0;
  Aabb bounds;
  Rgb8 background;
  int depth_bits = 16;
  uint16_t version = 0;  // what parse_header_common() read (the writer takes its own argument)
};

// Where the sequence header's fields start (bitstream.md section 2; video-stream.md keeps bytes
// 0..63 and the checksum, and has its own fields at 64..75).
namespace header_at {
inline constexpr size_t kVersion = 4;
inline constexpr size_t kHeaderSize = 6;
inline constexpr size_t kWidth = 8;  // after magic, version and header_size
inline constexpr size_t kBounds = 12;
inline constexpr size_t kBackground = 60;
inline constexpr size_t kDepthBits = 63;
inline constexpr size_t kFormatFields = 64;  // each format's own fields, up to the checksum
inline constexpr size_t kCrc = 76;           // CRC-32 of every byte before it
}  // namespace header_at

// Where a frame record's fixed fields start, from the record's first byte (section 3.1).
namespace record_at {
inline constexpr size_t kFrameType = 4;  // after record_size
inline constexpr size_t kFlags = 5;
inline constexpr size_t kStoreSlot = 6;
inline constexpr size_t kReferenceCount = 7;
inline constexpr size_t kFrameNumber = 8;
inline constexpr size_t kCamera = 12;
inline constexpr size_t kPayloadSize = 116;
inline constexpr size_t kReferences = kFrameFixedSize;  // then the payload, then record_crc
}  // namespace record_at
inline constexpr size_t kRecordSizeFieldBytes = 4;
inline constexpr size_t kReferenceNameBytes = 5;  // slot u8, frame_number u32
inline constexpr size_t kCrcBytes = 4;

// The writers of the byte order (little_endian.h), for the formats' own header fields.
using ibrac::put_f64;
using ibrac::put_u16;
using ibrac::put_u32;
using ibrac::put_u8;

// Writes bytes 0..63: magic, version, header_size 80, then the common fields.
void put_header_common(std::vector<uint8_t>& b, const uint8_t magic[4], uint16_t version,
                       const HeaderCommon& h);
// Appends header_crc (CRC-32 of bytes 0..75) to a header of 76 bytes.
void put_header_crc(std::vector<uint8_t>& b);

// Checks magic (`stream_kind` names the format in the message), version (oldest..newest), size,
// length and checksum, then reads bytes 8..63; `r` is left at byte 64 for the format's own
// fields.
Status parse_header_common(std::span<const uint8_t> bytes, const uint8_t magic[4],
                           uint16_t oldest_version, uint16_t newest_version,
                           const char* stream_kind, HeaderCommon* out, ByteReader* r);

// The fixed fields of a frame record (section 3.1) and what follows them.
struct RecordFields {
  uint8_t type = 0, flags = 0, store_slot = kNoSlot;
  uint32_t frame_number = 0;
  Camera camera;  // width and height from the sequence header
  std::vector<ReferenceName> references;
  std::span<const uint8_t> payload;
};

// The format's rule for frame_type, flags, store_slot and reference_count, checked right after
// size and checksum (section 3.3). `offset` is where the record starts in the stream.
using RecordKindCheck =
    std::function<Status(const RecordFields& fields, uint8_t reference_count, uint64_t offset)>;

// `record` is one whole record (its size field included), `offset` its place in the stream.
// Reference slots must be below `max_slots`. out->payload points into `record`.
Status parse_record(std::span<const uint8_t> record, uint64_t offset, int width, int height,
                    int max_slots, const RecordKindCheck& check_kind, RecordFields* out);

std::vector<uint8_t> write_record(const RecordFields& fields, std::span<const uint8_t> payload);

// The 13 f64 of a camera as section 3.1 lays them out (104 bytes), and their check of 3.3
// (finite, focal > 0, |position| <= 1e12, orthonormal basis); false if short or invalid.
inline constexpr size_t kCameraSize = 104;
void put_camera(std::vector<uint8_t>& b, const Camera& c);
// 3.3's check alone: a camera a record may carry.
bool stream_camera_valid(const Camera& c);
bool read_camera(ByteReader& r, int width, int height, Camera* out);

// The largest record a conforming encoder writes for this image size (section 7).
uint64_t max_record_size(int width, int height);

// Section 8: splits the records after an 80-byte header. `plausible_kind` says whether a
// frame_type and flags byte could start a record of this format (used to resynchronize).
void split_records(std::span<const uint8_t> file, uint64_t max_record,
                   bool (*plausible_kind)(uint8_t type, uint8_t flags),
                   std::vector<RecordSpan>* records, std::vector<Status>* damage);

}  // namespace ibrac::framing
