#include "decoder/video_stream.h"

#include <algorithm>
#include <cstring>

#include "decoder/byte_reader.h"
#include "decoder/crc32.h"
#include "decoder/intra_codec.h"
#include "decoder/range_coder.h"
#include "decoder/record_framing.h"

namespace ibrac {
namespace {

std::string at(uint64_t offset) {
  return " at byte " + std::to_string(offset);
}

uint32_t load_u32(const uint8_t* b) {
  return static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) |
         (static_cast<uint32_t>(b[2]) << 16) | (static_cast<uint32_t>(b[3]) << 24);
}

bool known_kind(uint8_t kind) {
  return kind == static_cast<uint8_t>(VideoRecordType::kExact) ||
         kind == static_cast<uint8_t>(VideoRecordType::kVideo) ||
         kind == static_cast<uint8_t>(VideoRecordType::kPreviewDepth);
}

// Section 4.1: the camera of a plain video frame is needed neither to decode nor to preview.
bool has_camera(VideoRecordType t) {
  return t != VideoRecordType::kVideo;
}

// Section 5: what a decoder holds by default, as for .ibrac streams (bitstream.md 7).
Status check_decode_size(const VideoSequenceHeader& seq, const std::string& where) {
  const uint64_t pixels = static_cast<uint64_t>(seq.width) * static_cast<uint64_t>(seq.height);
  if (pixels > kDefaultMaxDecodePixels)
    return limit_exceeded(
        where + ": " + std::to_string(seq.width) + "x" + std::to_string(seq.height) +
        " is more pixels than this decoder's limit of " + std::to_string(kDefaultMaxDecodePixels));
  return Status::Ok();
}

// Section 3.1: a LEB128 field of at most 5 bytes, minimal, below 2^32. The message names the
// record's offset, the field and the field's own offset.
Status read_leb128(std::span<const uint8_t> bytes, size_t* pos, uint64_t offset, const char* name,
                   uint32_t* out) {
  const std::string where = "video record" + at(offset) + ": " + name + at(offset + *pos) + ": ";
  uint64_t v = 0;
  for (int i = 0; i < kMaxLeb128Bytes; ++i) {
    if (*pos >= bytes.size()) return corrupt(where + "truncated (the LEB128 runs past the end)");
    const uint8_t b = bytes[(*pos)++];
    v |= static_cast<uint64_t>(b & 0x7F) << (7 * i);
    if (b & 0x80) continue;
    if (i > 0 && b == 0) return corrupt(where + "LEB128 is not minimal (ends with a zero byte)");
    if (v > 0xFFFFFFFFull) return corrupt(where + std::to_string(v) + " does not fit 32 bits");
    *out = static_cast<uint32_t>(v);
    return Status::Ok();
  }
  return corrupt(where + "LEB128 longer than 5 bytes");
}

// Section 3.2: everything of one record, in order. *framed becomes true once the record's
// extent is known and lies within `bytes`: an error after that is a damaged record in place.
Status read_record(std::span<const uint8_t> bytes, uint64_t offset, const VideoSequenceHeader& seq,
                   VideoRecord* out, size_t* size, bool* framed) {
  *framed = false;
  if (bytes.size() < 2)
    return corrupt("video record" + at(offset) + ": truncated, " + std::to_string(bytes.size()) +
                   " byte" + (bytes.size() == 1 ? "" : "s") + " left");
  const uint8_t kind = bytes[0], flags = bytes[1];
  if (!known_kind(kind))
    return corrupt("video record" + at(offset) + ": kind " + std::to_string(kind) +
                   " is not 1 (exact), 3 (video) or 4 (preview depth)");
  const auto type = static_cast<VideoRecordType>(kind);
  const uint8_t allowed = type == VideoRecordType::kVideo ? kVideoKeyFlag : 0;
  if (flags & ~allowed)
    return corrupt("video record" + at(offset) + ": flags" + at(offset + 1) + ": " +
                   std::to_string(flags) + " has reserved bits set");
  size_t pos = 2;
  VideoRecord r;
  r.type = type;
  r.key = (flags & kVideoKeyFlag) != 0;
  IBRAC_RETURN_IF_ERROR(read_leb128(bytes, &pos, offset, "frame_number", &r.frame_number));
  const uint64_t size_at = offset + pos;
  uint32_t payload_size = 0;
  IBRAC_RETURN_IF_ERROR(read_leb128(bytes, &pos, offset, "payload_size", &payload_size));
  if (payload_size > max_video_payload_size(seq))
    return limit_exceeded("video record" + at(offset) + ": payload_size" + at(size_at) + ": " +
                          std::to_string(payload_size) + " bytes, more than a " +
                          std::to_string(seq.width) + "x" + std::to_string(seq.height) +
                          " stream's limit of " + std::to_string(max_video_payload_size(seq)));
  const size_t fields = (has_camera(type) ? framing::kCameraSize : 0) +
                        (type == VideoRecordType::kPreviewDepth ? 2 : 0);
  const uint64_t total = pos + fields + uint64_t{payload_size} + 4;
  if (total > bytes.size())
    return corrupt("video record" + at(offset) + ": truncated, needs " + std::to_string(total) +
                   " bytes, " + std::to_string(bytes.size()) + " remain");
  *framed = true;
  *size = static_cast<size_t>(total);
  // From here on the record is in place: its messages name the frame number it says it has.
  const std::string in_frame =
      "video record" + at(offset) + ", frame " + std::to_string(r.frame_number) + ": ";
  const size_t crc_at = static_cast<size_t>(total) - 4;
  if (crc32(bytes.data(), crc_at) != load_u32(bytes.data() + crc_at))
    return corrupt(in_frame + "record_crc" + at(offset + crc_at) +
                   ": checksum mismatch (the record is damaged)");
  ByteReader rd(bytes.subspan(pos, fields), offset + pos);
  if (has_camera(type) && !framing::read_camera(rd, seq.width, seq.height, &r.camera))
    return corrupt(in_frame + "camera" + at(offset + pos) +
                   ": not finite with an orthonormal basis and positive focal");
  if (type == VideoRecordType::kPreviewDepth) {
    const uint64_t scale_at = rd.offset();
    const uint8_t scale = rd.u8(), dropped = rd.u8();
    if (scale != 1 && scale != 2 && scale != 4 && scale != 8)
      return corrupt(in_frame + "scale" + at(scale_at) + ": " + std::to_string(scale) +
                     " is not 1, 2, 4 or 8");
    if (dropped > seq.depth_bits - 8)
      return corrupt(in_frame + "dropped_bits" + at(scale_at + 1) + ": " + std::to_string(dropped) +
                     " is more than depth_bits - 8 = " + std::to_string(seq.depth_bits - 8));
    r.depth_format = {scale, dropped};
  }
  r.payload = bytes.subspan(pos + fields, payload_size);
  *out = r;
  return Status::Ok();
}

}  // namespace

bool is_video_stream(std::span<const uint8_t> bytes) {
  return bytes.size() >= 4 && std::memcmp(bytes.data(), kVideoMagic, 4) == 0;
}

const char* video_codec_id_name(VideoCodecId codec) {
  switch (codec) {
    case VideoCodecId::kAv1:
      return "av1";
    case VideoCodecId::kVp9:
      return "vp9";
    case VideoCodecId::kH264:
      return "h264";
  }
  return "unknown";
}

const char* video_record_type_name(VideoRecordType type) {
  switch (type) {
    case VideoRecordType::kExact:
      return "exact";
    case VideoRecordType::kVideo:
      return "video";
    case VideoRecordType::kPreviewDepth:
      return "preview depth";
  }
  return "unknown";
}

std::vector<uint8_t> write_video_sequence_header(const VideoSequenceHeader& h) {
  std::vector<uint8_t> b;
  b.reserve(kSequenceHeaderSize);
  framing::put_header_common(b, kVideoMagic, kVideoStreamVersion,
                             {h.width, h.height, h.bounds, h.background, h.depth_bits});
  framing::put_u8(b, static_cast<uint8_t>(h.codec));
  framing::put_u8(b, h.color);
  while (b.size() < 76) framing::put_u8(b, 0);  // reserved, bytes 66..75
  framing::put_header_crc(b);
  return b;
}

// Section 2.
Status parse_video_sequence_header(std::span<const uint8_t> bytes, VideoSequenceHeader* out) {
  framing::HeaderCommon common;
  ByteReader r(bytes);
  IBRAC_RETURN_IF_ERROR(framing::parse_header_common(bytes, kVideoMagic, kVideoStreamVersion,
                                                     kVideoStreamVersion, "ibrac video stream",
                                                     &common, &r));
  VideoSequenceHeader h;
  h.width = common.width;
  h.height = common.height;
  h.bounds = common.bounds;
  h.background = common.background;
  h.depth_bits = common.depth_bits;
  const uint8_t codec = r.u8();
  if (codec < 1 || codec > 3)
    return unsupported("sequence header: codec " + std::to_string(codec) +
                       " at byte 64 is not 1 (AV1), 2 (VP9) or 3 (H.264)");
  h.codec = static_cast<VideoCodecId>(codec);
  h.color = r.u8();
  if (h.color != kColorBt709Limited)
    return unsupported("sequence header: color " + std::to_string(h.color) +
                       " at byte 65 is not 1 (BT.709 limited range)");
  for (int i = 66; i < 76; ++i)
    if (r.u8() != 0) return corrupt("sequence header: reserved bytes 66..75 are not zero");
  *out = h;
  return Status::Ok();
}

uint64_t max_video_payload_size(const VideoSequenceHeader& seq) {
  // As bitstream.md 7: an I-frame's payload is at most ~6 bytes per pixel even for noise.
  return 1024 + 8ull * static_cast<uint64_t>(seq.width) * static_cast<uint64_t>(seq.height);
}

void put_leb128(std::vector<uint8_t>& b, uint32_t v) {
  while (v >= 0x80) {
    b.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  b.push_back(static_cast<uint8_t>(v));
}

std::vector<uint8_t> write_video_record(const VideoRecord& r, std::span<const uint8_t> payload) {
  std::vector<uint8_t> b;
  b.reserve(2 + 2 * kMaxLeb128Bytes + framing::kCameraSize + 2 + payload.size() + 4);
  framing::put_u8(b, static_cast<uint8_t>(r.type));
  framing::put_u8(b, r.type == VideoRecordType::kVideo && r.key ? kVideoKeyFlag : 0);
  put_leb128(b, r.frame_number);
  put_leb128(b, static_cast<uint32_t>(payload.size()));
  if (has_camera(r.type)) framing::put_camera(b, r.camera);
  if (r.type == VideoRecordType::kPreviewDepth) {
    framing::put_u8(b, static_cast<uint8_t>(r.depth_format.scale));
    framing::put_u8(b, static_cast<uint8_t>(r.depth_format.dropped_bits));
  }
  b.insert(b.end(), payload.begin(), payload.end());
  framing::put_u32(b, crc32(b.data(), b.size()));
  return b;
}

Status read_video_record(std::span<const uint8_t> bytes, uint64_t offset,
                         const VideoSequenceHeader& seq, VideoRecord* out, size_t* size) {
  bool framed = false;
  return read_record(bytes, offset, seq, out, size, &framed);
}

Status parse_video_record(std::span<const uint8_t> record, uint64_t offset,
                          const VideoSequenceHeader& seq, VideoRecord* out) {
  size_t size = 0;
  IBRAC_RETURN_IF_ERROR(read_video_record(record, offset, seq, out, &size));
  if (size != record.size())
    return corrupt("video record" + at(offset) + ": " + std::to_string(record.size() - size) +
                   " bytes follow its record_crc" + at(offset + size));
  return Status::Ok();
}

// Section 5.
Status index_video_stream(std::span<const uint8_t> file, VideoStreamIndex* out) {
  IBRAC_RETURN_IF_ERROR(parse_video_sequence_header(file, &out->header));
  out->records.clear();
  out->damage.clear();
  const VideoSequenceHeader& seq = out->header;
  auto read_at = [&](uint64_t p, size_t* size, bool* framed) {
    VideoRecord r;
    return read_record(file.subspan(p), p, seq, &r, size, framed);
  };
  uint64_t pos = kSequenceHeaderSize;
  while (pos < file.size()) {
    size_t size = 0;
    bool framed = false;
    const Status s = read_at(pos, &size, &framed);
    if (s.ok()) {
      out->records.push_back({pos, file.subspan(pos, size)});
      pos += size;
      continue;
    }
    // A record in place whose checksum or camera fails is listed, for the decoder to report
    // (with its frame number); anything else is reported here. Either way the split resumes at
    // the first later offset where a plausible record starts: its size fields may be the
    // damaged part.
    if (framed)
      out->records.push_back({pos, file.subspan(pos, size)});
    else
      out->damage.push_back(s);
    uint64_t next = pos + 1;
    for (bool f = false; next < file.size(); ++next)
      if (read_at(next, &size, &f).ok()) break;
    pos = next;
  }
  return Status::Ok();
}

// Section 4.2.
int preview_depth_width(const VideoSequenceHeader& seq, const PreviewDepthFormat& format) {
  return (seq.width + format.scale - 1) / format.scale;
}
int preview_depth_height(const VideoSequenceHeader& seq, const PreviewDepthFormat& format) {
  return (seq.height + format.scale - 1) / format.scale;
}
uint32_t preview_depth_max_code(const VideoSequenceHeader& seq, const PreviewDepthFormat& format) {
  const uint32_t q = (1u << seq.depth_bits) - 1u;
  return ((q - 1) >> format.dropped_bits) + 1;
}
uint16_t restore_preview_depth_code(uint32_t reduced, const VideoSequenceHeader& seq,
                                    const PreviewDepthFormat& format) {
  if (reduced == 0) return 0;
  const int k = format.dropped_bits;
  const uint32_t q = (1u << seq.depth_bits) - 1u;
  const uint32_t mid = k > 0 ? 1u << (k - 1) : 0u;  // the middle of the 2^k codes it stands for
  return static_cast<uint16_t>(std::min(q, ((reduced - 1) << k) + 1 + mid));
}

Status decode_preview_depth(const VideoSequenceHeader& seq, const PreviewDepthFormat& format,
                            std::span<const uint8_t> payload, const std::string& where,
                            std::vector<uint16_t>* depth_codes) {
  IBRAC_RETURN_IF_ERROR(check_decode_size(seq, where));
  const int sw = preview_depth_width(seq, format), sh = preview_depth_height(seq, format);
  std::vector<uint16_t> small(static_cast<size_t>(sw) * static_cast<size_t>(sh), 0);
  RangeDecoder rc(payload.data(), payload.size());
  if (!code_depth(rc, sw, sh, preview_depth_max_code(seq, format), small.data()) || rc.failed())
    return corrupt(where + ": preview depth payload is damaged or truncated");
  const size_t n = static_cast<size_t>(seq.width) * static_cast<size_t>(seq.height);
  depth_codes->assign(n, 0);
  const int s = format.scale;
  for (int y = 0; y < seq.height; ++y) {
    const uint16_t* row = small.data() + static_cast<size_t>(y / s) * sw;
    uint16_t* out = depth_codes->data() + static_cast<size_t>(y) * seq.width;
    for (int x = 0; x < seq.width; ++x)
      out[x] = restore_preview_depth_code(row[x / s], seq, format);
  }
  return Status::Ok();
}

// Section 4.3.
Status decode_exact_frame(const VideoSequenceHeader& seq, std::span<const uint8_t> payload,
                          const std::string& where, ColorImage* color,
                          std::vector<uint16_t>* depth_codes) {
  IBRAC_RETURN_IF_ERROR(check_decode_size(seq, where));
  const size_t n = static_cast<size_t>(seq.width) * static_cast<size_t>(seq.height);
  *color = ColorImage(seq.width, seq.height);
  depth_codes->assign(n, 0);
  RangeDecoder rc(payload.data(), payload.size());
  if (!code_intra(rc, seq.width, seq.height, (1u << seq.depth_bits) - 1u, depth_codes->data(),
                  color->pixels.data()) ||
      rc.failed())
    return corrupt(where + ": exact frame payload is damaged or truncated");
  return Status::Ok();
}

}  // namespace ibrac
