#include "decoder/record_framing.h"

#include <cmath>
#include <cstring>

#include "decoder/crc32.h"

namespace ibrac::framing {
namespace {

std::string at(uint64_t offset) {
  return " at byte " + std::to_string(offset);
}

void put_vec(std::vector<uint8_t>& b, const Vec3& v) {
  put_f64(b, v.x);
  put_f64(b, v.y);
  put_f64(b, v.z);
}
Vec3 get_vec(ByteReader& r) {
  const double x = r.f64(), y = r.f64(), z = r.f64();
  return {x, y, z};
}
bool finite(const Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Section 3.1: the basis must be orthonormal to 1e-9; the encoder builds it with sqrt only.
bool orthonormal(const Camera& c) {
  const double e = 1e-9;
  return std::fabs(dot(c.right, c.right) - 1) < e && std::fabs(dot(c.up, c.up) - 1) < e &&
         std::fabs(dot(c.forward, c.forward) - 1) < e && std::fabs(dot(c.right, c.up)) < e &&
         std::fabs(dot(c.right, c.forward)) < e && std::fabs(dot(c.up, c.forward)) < e;
}

}  // namespace

void put_header_common(std::vector<uint8_t>& b, const uint8_t magic[4], uint16_t version,
                       const HeaderCommon& h) {
  b.insert(b.end(), magic, magic + 4);
  put_u16(b, version);
  put_u16(b, static_cast<uint16_t>(kSequenceHeaderSize));
  put_u16(b, static_cast<uint16_t>(h.width));
  put_u16(b, static_cast<uint16_t>(h.height));
  put_vec(b, h.bounds.lo);
  put_vec(b, h.bounds.hi);
  put_u8(b, h.background.r);
  put_u8(b, h.background.g);
  put_u8(b, h.background.b);
  put_u8(b, static_cast<uint8_t>(h.depth_bits));
}

void put_header_crc(std::vector<uint8_t>& b) {
  put_u32(b, crc32(b.data(), b.size()));
}

// Section 2.
Status parse_header_common(std::span<const uint8_t> bytes, const uint8_t magic[4],
                           uint16_t oldest_version, uint16_t newest_version,
                           const char* stream_kind, HeaderCommon* out, ByteReader* r) {
  if (bytes.size() < header_at::kWidth)
    return corrupt("sequence header: stream is " + std::to_string(bytes.size()) +
                   " bytes, too short for a header");
  if (std::memcmp(bytes.data(), magic, 4) != 0)
    return corrupt(std::string("sequence header: wrong magic at byte 0 (not an ") + stream_kind +
                   ")");
  *r = ByteReader(bytes);
  r->bytes(header_at::kVersion);
  const uint16_t stream_version = r->u16();
  if (stream_version < oldest_version || stream_version > newest_version)
    return unsupported("sequence header: version " + std::to_string(stream_version) +
                       at(header_at::kVersion) + "; this decoder reads version " +
                       (oldest_version == newest_version ? std::to_string(newest_version)
                                                         : std::to_string(oldest_version) + " to " +
                                                               std::to_string(newest_version)));
  const uint16_t size = r->u16();
  if (size != kSequenceHeaderSize)
    return corrupt("sequence header: size " + std::to_string(size) + at(header_at::kHeaderSize) +
                   ", expected " + std::to_string(kSequenceHeaderSize));
  if (bytes.size() < kSequenceHeaderSize)
    return corrupt("sequence header: truncated, " + std::to_string(bytes.size()) + " of " +
                   std::to_string(kSequenceHeaderSize) + " bytes");
  if (crc32(bytes.data(), header_at::kCrc) != load_u32(bytes.data() + header_at::kCrc))
    return corrupt("sequence header: checksum mismatch" + at(header_at::kCrc));
  HeaderCommon h;
  h.version = stream_version;
  h.width = r->u16();
  h.height = r->u16();
  if (h.width < 1 || h.height < 1 || h.width > kMaxDimension || h.height > kMaxDimension)
    return limit_exceeded("sequence header: image size " + std::to_string(h.width) + "x" +
                          std::to_string(h.height) + at(header_at::kWidth) + " is outside 1.." +
                          std::to_string(kMaxDimension));
  h.bounds.lo = get_vec(*r);
  h.bounds.hi = get_vec(*r);
  if (!finite(h.bounds.lo) || !finite(h.bounds.hi) || !(h.bounds.lo.x < h.bounds.hi.x) ||
      !(h.bounds.lo.y < h.bounds.hi.y) || !(h.bounds.lo.z < h.bounds.hi.z) ||
      length(h.bounds.hi - h.bounds.lo) > 1e12)
    return corrupt("sequence header: scene bounds" + at(header_at::kBounds) +
                   " are not a finite, non-empty box");
  h.background.r = r->u8();
  h.background.g = r->u8();
  h.background.b = r->u8();
  h.depth_bits = r->u8();
  if (h.depth_bits < 8 || h.depth_bits > 16)
    return corrupt("sequence header: depth_bits " + std::to_string(h.depth_bits) +
                   at(header_at::kDepthBits) + " is outside 8..16");
  *out = h;
  return Status::Ok();
}

uint64_t max_record_size(int width, int height) {
  // An I-frame's payload is at most ~6 bytes per pixel even for noise (section 7).
  const uint64_t pixels = static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  return kFrameFixedSize + uint64_t{kReferenceNameBytes} * kMaxReferences + kCrcBytes + 1024 +
         8 * pixels;
}

std::vector<uint8_t> write_record(const RecordFields& h, std::span<const uint8_t> payload) {
  std::vector<uint8_t> b;
  const size_t body = kFrameFixedSize - kRecordSizeFieldBytes +
                      kReferenceNameBytes * h.references.size() + payload.size() + kCrcBytes;
  b.reserve(kRecordSizeFieldBytes + body);
  put_u32(b, static_cast<uint32_t>(body));
  put_u8(b, h.type);
  put_u8(b, h.flags);
  put_u8(b, h.store_slot);
  put_u8(b, static_cast<uint8_t>(h.references.size()));
  put_u32(b, h.frame_number);
  put_camera(b, h.camera);
  put_u32(b, static_cast<uint32_t>(payload.size()));
  for (const ReferenceName& r : h.references) {
    put_u8(b, r.slot);
    put_u32(b, r.frame_number);
  }
  b.insert(b.end(), payload.begin(), payload.end());
  put_u32(b, crc32(b.data() + record_at::kFrameType, b.size() - record_at::kFrameType));
  return b;
}

// Section 3.
Status parse_record(std::span<const uint8_t> record, uint64_t offset, int width, int height,
                    int max_slots, const RecordKindCheck& check_kind, RecordFields* out) {
  ByteReader r(record, offset);
  const uint32_t body = r.u32();
  if (!r.ok()) return corrupt("frame record" + at(offset) + ": truncated size field");
  if (body + uint64_t{kRecordSizeFieldBytes} != record.size())
    return corrupt("frame record" + at(offset) + ": size field says " + std::to_string(body) +
                   " bytes, record holds " + std::to_string(record.size() - kRecordSizeFieldBytes));
  if (body < kFrameFixedSize)
    return corrupt("frame record" + at(offset) + ": size " + std::to_string(body) +
                   " is smaller than a frame header");
  // record_crc covers everything from frame_type up to itself.
  const size_t crc_at = record.size() - kCrcBytes;
  if (crc32(record.data() + record_at::kFrameType, crc_at - record_at::kFrameType) !=
      load_u32(record.data() + crc_at))
    return corrupt("frame record" + at(offset) + ": checksum mismatch (the frame is damaged)");
  RecordFields h;
  h.type = r.u8();
  h.flags = r.u8();
  h.store_slot = r.u8();
  const uint8_t nrefs = r.u8();
  IBRAC_RETURN_IF_ERROR(check_kind(h, nrefs, offset));
  h.frame_number = r.u32();
  // The size check above guarantees the fixed fields are there: only the values can fail.
  if (!read_camera(r, width, height, &h.camera))
    return corrupt("frame record" + at(offset + record_at::kCamera) +
                   ": camera is not finite with an orthonormal basis and positive focal");
  const uint32_t payload_size = r.u32();
  for (uint8_t i = 0; i < nrefs; ++i) {
    ReferenceName n;
    n.slot = r.u8();
    n.frame_number = r.u32();
    if (n.slot >= max_slots)
      return corrupt(
          "frame record" + at(offset + record_at::kReferences + kReferenceNameBytes * i) +
          ": reference slot " + std::to_string(n.slot) + " is outside the header's max_references");
    h.references.push_back(n);
  }
  if (static_cast<uint64_t>(payload_size) + kCrcBytes != r.remaining())
    return corrupt("frame record" + at(offset + record_at::kPayloadSize) + ": payload size " +
                   std::to_string(payload_size) + " does not match the record");
  h.payload = r.bytes(payload_size);
  if (!r.ok()) return corrupt("frame record" + at(r.error_offset()) + ": truncated");
  *out = std::move(h);
  return Status::Ok();
}

// Section 8.
void split_records(std::span<const uint8_t> file, uint64_t max_record,
                   bool (*plausible_kind)(uint8_t type, uint8_t flags),
                   std::vector<RecordSpan>* records, std::vector<Status>* damage) {
  records->clear();
  damage->clear();
  uint64_t pos = kSequenceHeaderSize;
  auto plausible = [&](uint64_t p) {
    if (file.size() - p < kRecordSizeFieldBytes + kFrameFixedSize) return false;
    const uint8_t* b = file.data() + p;
    const uint64_t record = load_u32(b) + uint64_t{kRecordSizeFieldBytes};
    if (record < kRecordSizeFieldBytes + kFrameFixedSize || record > max_record ||
        record > file.size() - p)
      return false;
    if (!plausible_kind(b[record_at::kFrameType], b[record_at::kFlags])) return false;
    const size_t crc_at = record - kCrcBytes;
    return crc32(b + record_at::kFrameType, crc_at - record_at::kFrameType) == load_u32(b + crc_at);
  };
  while (pos < file.size()) {
    const uint64_t left = file.size() - pos;
    if (left < kRecordSizeFieldBytes) {
      damage->push_back(corrupt("stream" + at(pos) + ": " + std::to_string(left) +
                                " stray bytes after the last frame"));
      break;
    }
    const uint64_t body = load_u32(file.data() + pos);
    const uint64_t record = body + kRecordSizeFieldBytes;
    if (record <= left && record <= max_record && body >= kFrameFixedSize) {
      records->push_back({pos, file.subspan(pos, record)});
      pos += record;
      continue;
    }
    // The size field is damaged or the stream is truncated: report it, then look for the next
    // record whose checksum holds.
    if (record > left && record <= max_record)
      damage->push_back(corrupt("frame record" + at(pos) + ": truncated, claims " +
                                std::to_string(body) + " bytes, " +
                                std::to_string(left - kRecordSizeFieldBytes) + " remain"));
    else
      damage->push_back(corrupt("frame record" + at(pos) + ": size field " + std::to_string(body) +
                                " is impossible"));
    uint64_t next = pos + 1;
    while (next < file.size() && !plausible(next)) ++next;
    if (next >= file.size()) break;
    pos = next;
  }
}

}  // namespace ibrac::framing

namespace ibrac::framing {

// The camera of section 3.1 (bytes 12..115 of a frame record), for formats that frame it
// otherwise (video-stream.md version 2).
void put_camera(std::vector<uint8_t>& b, const Camera& c) {
  put_vec(b, c.position);
  put_vec(b, c.right);
  put_vec(b, c.up);
  put_vec(b, c.forward);
  put_f64(b, c.focal);
}

bool stream_camera_valid(const Camera& c) {
  return finite(c.position) && finite(c.right) && finite(c.up) && finite(c.forward) &&
         std::isfinite(c.focal) && c.focal > 0 && orthonormal(c) && length(c.position) <= 1e12;
}

bool read_camera(ByteReader& r, int width, int height, Camera* out) {
  Camera c;
  c.width = width;
  c.height = height;
  c.position = get_vec(r);
  c.right = get_vec(r);
  c.up = get_vec(r);
  c.forward = get_vec(r);
  c.focal = r.f64();
  if (!r.ok() || !stream_camera_valid(c)) return false;
  *out = c;
  return true;
}

}  // namespace ibrac::framing
