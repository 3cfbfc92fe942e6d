#include "decoder/video_stream.h"

#include <cstring>

#include "decoder/byte_reader.h"
#include "decoder/intra_codec.h"
#include "decoder/range_coder.h"
#include "decoder/record_framing.h"

namespace ibrac {
namespace {

std::string at(uint64_t offset) {
  return " at byte " + std::to_string(offset);
}

// Section 3: the record types and their flags; no store slot and no references in version 1.
Status check_video_kind(const framing::RecordFields& h, uint8_t nrefs, uint64_t offset) {
  const uint8_t t = h.type;
  if (t != static_cast<uint8_t>(VideoRecordType::kExact) &&
      t != static_cast<uint8_t>(VideoRecordType::kVideo) &&
      t != static_cast<uint8_t>(VideoRecordType::kPreviewDepth))
    return corrupt("frame record" + at(offset + 4) + ": unknown video stream record type " +
                   std::to_string(t));
  const uint8_t allowed = t == static_cast<uint8_t>(VideoRecordType::kVideo) ? kVideoKeyFlag : 0;
  if (h.flags & ~allowed)
    return corrupt("frame record" + at(offset + 5) + ": reserved flag bits set");
  if (h.store_slot != kNoSlot)
    return corrupt("frame record" + at(offset + 6) + ": store slot " +
                   std::to_string(h.store_slot) + " is invalid (video streams store nothing)");
  if (nrefs != 0)
    return corrupt("frame record" + at(offset + 7) + ": " + std::to_string(nrefs) +
                   " references (video stream records name none)");
  return Status::Ok();
}

bool plausible_video_kind(uint8_t type, uint8_t flags) {
  if (type == static_cast<uint8_t>(VideoRecordType::kVideo)) return (flags & ~kVideoKeyFlag) == 0;
  return (type == static_cast<uint8_t>(VideoRecordType::kExact) ||
          type == static_cast<uint8_t>(VideoRecordType::kPreviewDepth)) &&
         flags == 0;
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
                                                     "ibrac video stream", &common, &r));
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

uint64_t max_video_record_size(const VideoSequenceHeader& seq) {
  return framing::max_record_size(seq.width, seq.height);
}

std::vector<uint8_t> write_video_record(const VideoRecord& r, std::span<const uint8_t> payload) {
  framing::RecordFields f;
  f.type = static_cast<uint8_t>(r.type);
  f.flags = r.type == VideoRecordType::kVideo && r.key ? kVideoKeyFlag : 0;
  f.store_slot = kNoSlot;
  f.frame_number = r.frame_number;
  f.camera = r.camera;
  return framing::write_record(f, payload);
}

// Section 3.
Status parse_video_record(std::span<const uint8_t> record, uint64_t offset,
                          const VideoSequenceHeader& seq, VideoRecord* out) {
  if (record.size() > max_video_record_size(seq))
    return limit_exceeded("frame record" + at(offset) + ": " + std::to_string(record.size()) +
                          " bytes, more than a " + std::to_string(seq.width) + "x" +
                          std::to_string(seq.height) + " stream's limit of " +
                          std::to_string(max_video_record_size(seq)));
  framing::RecordFields f;
  IBRAC_RETURN_IF_ERROR(
      framing::parse_record(record, offset, seq.width, seq.height, 0, check_video_kind, &f));
  VideoRecord v;
  v.type = static_cast<VideoRecordType>(f.type);
  v.key = (f.flags & kVideoKeyFlag) != 0;
  v.frame_number = f.frame_number;
  v.camera = f.camera;
  v.payload = f.payload;
  *out = v;
  return Status::Ok();
}

Status index_video_stream(std::span<const uint8_t> file, VideoStreamIndex* out) {
  IBRAC_RETURN_IF_ERROR(parse_video_sequence_header(file, &out->header));
  framing::split_records(file, max_video_record_size(out->header), plausible_video_kind,
                         &out->records, &out->damage);
  return Status::Ok();
}

// Section 4.2.
Status decode_preview_depth(const VideoSequenceHeader& seq, std::span<const uint8_t> payload,
                            const std::string& where, std::vector<uint16_t>* depth_codes) {
  IBRAC_RETURN_IF_ERROR(check_decode_size(seq, where));
  const size_t n = static_cast<size_t>(seq.width) * static_cast<size_t>(seq.height);
  depth_codes->assign(n, 0);
  RangeDecoder rc(payload.data(), payload.size());
  if (!code_depth(rc, seq.width, seq.height, (1u << seq.depth_bits) - 1u, depth_codes->data()) ||
      rc.failed())
    return corrupt(where + ": preview depth payload is damaged or truncated");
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
