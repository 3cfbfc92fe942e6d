#include "decoder/bitstream.h"

#include <cmath>
#include <cstring>

#include "decoder/byte_reader.h"
#include "decoder/crc32.h"

namespace ibrac {
namespace {

std::string at(uint64_t offset) {
  return " at byte " + std::to_string(offset);
}

void put_u8(std::vector<uint8_t>& b, uint8_t v) {
  b.push_back(v);
}
void put_u16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v));
  b.push_back(static_cast<uint8_t>(v >> 8));
}
void put_u32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<uint8_t>& b, double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_u32(b, static_cast<uint32_t>(bits));
  put_u32(b, static_cast<uint32_t>(bits >> 32));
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

std::vector<uint8_t> write_sequence_header(const SequenceHeader& h) {
  std::vector<uint8_t> b;
  b.reserve(kSequenceHeaderSize);
  b.insert(b.end(), kMagic, kMagic + 4);
  put_u16(b, kBitstreamVersion);
  put_u16(b, static_cast<uint16_t>(kSequenceHeaderSize));
  put_u16(b, static_cast<uint16_t>(h.width));
  put_u16(b, static_cast<uint16_t>(h.height));
  put_vec(b, h.bounds.lo);
  put_vec(b, h.bounds.hi);
  put_u8(b, h.background.r);
  put_u8(b, h.background.g);
  put_u8(b, h.background.b);
  put_u8(b, static_cast<uint8_t>(h.depth_bits));
  put_f64(b, h.tolerance);
  put_u8(b, static_cast<uint8_t>(h.max_references));
  put_u8(b, 0);   // flags
  put_u16(b, 0);  // reserved
  put_u32(b, crc32(b.data(), b.size()));
  return b;
}

// Section 2.
Status parse_sequence_header(std::span<const uint8_t> bytes, SequenceHeader* out) {
  if (bytes.size() < 8)
    return corrupt("sequence header: stream is " + std::to_string(bytes.size()) +
                   " bytes, too short for a header");
  if (std::memcmp(bytes.data(), kMagic, 4) != 0)
    return corrupt("sequence header: wrong magic at byte 0 (not an ibrac stream)");
  ByteReader r(bytes);
  r.bytes(4);
  const uint16_t version = r.u16();
  if (version != kBitstreamVersion)
    return unsupported("sequence header: version " + std::to_string(version) +
                       " at byte 4; this decoder reads version " +
                       std::to_string(kBitstreamVersion));
  const uint16_t size = r.u16();
  if (size != kSequenceHeaderSize)
    return corrupt("sequence header: size " + std::to_string(size) + " at byte 6, expected 80");
  if (bytes.size() < kSequenceHeaderSize)
    return corrupt("sequence header: truncated, " + std::to_string(bytes.size()) + " of 80 bytes");
  const uint32_t stored_crc =
      static_cast<uint32_t>(bytes[76]) | (static_cast<uint32_t>(bytes[77]) << 8) |
      (static_cast<uint32_t>(bytes[78]) << 16) | (static_cast<uint32_t>(bytes[79]) << 24);
  if (crc32(bytes.data(), 76) != stored_crc)
    return corrupt("sequence header: checksum mismatch at byte 76");
  SequenceHeader h;
  h.width = r.u16();
  h.height = r.u16();
  if (h.width < 1 || h.height < 1 || h.width > kMaxDimension || h.height > kMaxDimension)
    return limit_exceeded("sequence header: image size " + std::to_string(h.width) + "x" +
                          std::to_string(h.height) + " at byte 8 is outside 1..8192");
  h.bounds.lo = get_vec(r);
  h.bounds.hi = get_vec(r);
  if (!finite(h.bounds.lo) || !finite(h.bounds.hi) || !(h.bounds.lo.x < h.bounds.hi.x) ||
      !(h.bounds.lo.y < h.bounds.hi.y) || !(h.bounds.lo.z < h.bounds.hi.z) ||
      length(h.bounds.hi - h.bounds.lo) > 1e12)
    return corrupt("sequence header: scene bounds at byte 12 are not a finite, non-empty box");
  h.background.r = r.u8();
  h.background.g = r.u8();
  h.background.b = r.u8();
  h.depth_bits = r.u8();
  if (h.depth_bits < 8 || h.depth_bits > 16)
    return corrupt("sequence header: depth_bits " + std::to_string(h.depth_bits) +
                   " at byte 63 is outside 8..16");
  h.tolerance = r.f64();
  if (!(h.tolerance > 0 && h.tolerance <= 1))
    return corrupt("sequence header: tolerance at byte 64 is not in (0, 1]");
  h.max_references = r.u8();
  if (h.max_references < 1 || h.max_references > kMaxReferences)
    return limit_exceeded("sequence header: max_references " + std::to_string(h.max_references) +
                          " at byte 72 is outside 1..8");
  if (r.u8() != 0 || r.u16() != 0)
    return corrupt("sequence header: reserved bits at bytes 73..75 are not zero");
  *out = h;
  return Status::Ok();
}

uint64_t max_frame_record_size(const SequenceHeader& seq) {
  // An I-frame's payload is at most ~6 bytes per pixel even for noise (section 7).
  const uint64_t pixels = static_cast<uint64_t>(seq.width) * static_cast<uint64_t>(seq.height);
  return kFrameFixedSize + 5ull * kMaxReferences + 4 + 1024 + 8 * pixels;
}

std::vector<uint8_t> write_frame_record(const FrameHeader& h, std::span<const uint8_t> payload) {
  std::vector<uint8_t> b;
  const size_t body = kFrameFixedSize - 4 + 5 * h.references.size() + payload.size() + 4;
  b.reserve(4 + body);
  put_u32(b, static_cast<uint32_t>(body));
  put_u8(b, static_cast<uint8_t>(h.type));
  put_u8(b, h.store ? 1 : 0);
  put_u8(b, h.store ? h.store_slot : kNoSlot);
  put_u8(b, static_cast<uint8_t>(h.references.size()));
  put_u32(b, h.frame_number);
  put_vec(b, h.camera.position);
  put_vec(b, h.camera.right);
  put_vec(b, h.camera.up);
  put_vec(b, h.camera.forward);
  put_f64(b, h.camera.focal);
  put_u32(b, static_cast<uint32_t>(payload.size()));
  for (const ReferenceName& r : h.references) {
    put_u8(b, r.slot);
    put_u32(b, r.frame_number);
  }
  b.insert(b.end(), payload.begin(), payload.end());
  put_u32(b, crc32(b.data() + 4, b.size() - 4));
  return b;
}

// Section 3.
Status parse_frame_record(std::span<const uint8_t> record, uint64_t offset,
                          const SequenceHeader& seq, FrameHeader* out) {
  ByteReader r(record, offset);
  const uint32_t body = r.u32();
  if (!r.ok()) return corrupt("frame record" + at(offset) + ": truncated size field");
  if (body + 4ull != record.size())
    return corrupt("frame record" + at(offset) + ": size field says " + std::to_string(body) +
                   " bytes, record holds " + std::to_string(record.size() - 4));
  if (body < kFrameFixedSize)
    return corrupt("frame record" + at(offset) + ": size " + std::to_string(body) +
                   " is smaller than a frame header");
  const uint32_t stored_crc = static_cast<uint32_t>(record[record.size() - 4]) |
                              (static_cast<uint32_t>(record[record.size() - 3]) << 8) |
                              (static_cast<uint32_t>(record[record.size() - 2]) << 16) |
                              (static_cast<uint32_t>(record[record.size() - 1]) << 24);
  if (crc32(record.data() + 4, record.size() - 8) != stored_crc)
    return corrupt("frame record" + at(offset) + ": checksum mismatch (the frame is damaged)");
  FrameHeader h;
  const uint8_t type = r.u8();
  if (type != 1 && type != 2)
    return corrupt("frame record" + at(offset + 4) + ": unknown frame type " +
                   std::to_string(type));
  h.type = static_cast<FrameType>(type);
  const uint8_t flags = r.u8();
  if (flags > 1) return corrupt("frame record" + at(offset + 5) + ": reserved flag bits set");
  h.store = flags & 1;
  h.store_slot = r.u8();
  if (h.store ? h.store_slot >= seq.max_references : h.store_slot != kNoSlot)
    return corrupt("frame record" + at(offset + 6) + ": store slot " +
                   std::to_string(h.store_slot) + " is invalid");
  const uint8_t nrefs = r.u8();
  if (h.type == FrameType::kIntra ? nrefs != 0 : (nrefs < 1 || nrefs > seq.max_references))
    return corrupt("frame record" + at(offset + 7) + ": " + std::to_string(nrefs) +
                   " references for a " + (type == 1 ? "I" : "P") + "-frame");
  if (h.type == FrameType::kPredicted && nrefs != 1)
    return unsupported("frame record" + at(offset + 7) +
                       ": several references per frame are not in version 1");
  h.frame_number = r.u32();
  Camera& c = h.camera;
  c.width = seq.width;
  c.height = seq.height;
  c.position = get_vec(r);
  c.right = get_vec(r);
  c.up = get_vec(r);
  c.forward = get_vec(r);
  c.focal = r.f64();
  if (!finite(c.position) || !finite(c.right) || !finite(c.up) || !finite(c.forward) ||
      !std::isfinite(c.focal) || !(c.focal > 0) || !orthonormal(c) || length(c.position) > 1e12)
    return corrupt("frame record" + at(offset + 12) +
                   ": camera is not finite with an orthonormal basis and positive focal");
  const uint32_t payload_size = r.u32();
  for (uint8_t i = 0; i < nrefs; ++i) {
    ReferenceName n;
    n.slot = r.u8();
    n.frame_number = r.u32();
    if (n.slot >= seq.max_references)
      return corrupt("frame record" + at(offset + kFrameFixedSize + 5 * i) + ": reference slot " +
                     std::to_string(n.slot) + " is outside the header's max_references");
    h.references.push_back(n);
  }
  if (static_cast<uint64_t>(payload_size) + 4 != r.remaining())
    return corrupt("frame record" + at(offset + 116) + ": payload size " +
                   std::to_string(payload_size) + " does not match the record");
  h.payload = r.bytes(payload_size);
  if (!r.ok()) return corrupt("frame record" + at(r.error_offset()) + ": truncated");
  *out = std::move(h);
  return Status::Ok();
}

// Section 8.
Status index_stream(std::span<const uint8_t> file, StreamIndex* out) {
  IBRAC_RETURN_IF_ERROR(parse_sequence_header(file, &out->header));
  out->frames.clear();
  out->damage.clear();
  const uint64_t max_record = max_frame_record_size(out->header);
  uint64_t pos = kSequenceHeaderSize;
  auto plausible = [&](uint64_t p, uint64_t* size) {
    if (file.size() - p < 4 + kFrameFixedSize) return false;
    const uint8_t* b = file.data() + p;
    const uint64_t body = static_cast<uint64_t>(b[0]) | (static_cast<uint64_t>(b[1]) << 8) |
                          (static_cast<uint64_t>(b[2]) << 16) | (static_cast<uint64_t>(b[3]) << 24);
    if (body < kFrameFixedSize || body + 4 > max_record || body + 4 > file.size() - p) return false;
    if ((b[4] != 1 && b[4] != 2) || b[5] > 1) return false;
    const uint8_t* end = b + 4 + body;
    const uint32_t stored = static_cast<uint32_t>(end[-4]) | (static_cast<uint32_t>(end[-3]) << 8) |
                            (static_cast<uint32_t>(end[-2]) << 16) |
                            (static_cast<uint32_t>(end[-1]) << 24);
    if (crc32(b + 4, body - 4) != stored) return false;
    *size = body + 4;
    return true;
  };
  while (pos < file.size()) {
    const uint64_t left = file.size() - pos;
    if (left < 4) {
      out->damage.push_back(corrupt("stream" + at(pos) + ": " + std::to_string(left) +
                                    " stray bytes after the last frame"));
      break;
    }
    const uint8_t* b = file.data() + pos;
    const uint64_t body = static_cast<uint64_t>(b[0]) | (static_cast<uint64_t>(b[1]) << 8) |
                          (static_cast<uint64_t>(b[2]) << 16) | (static_cast<uint64_t>(b[3]) << 24);
    if (body + 4 <= left && body + 4 <= max_record && body >= kFrameFixedSize) {
      out->frames.push_back({pos, file.subspan(pos, body + 4)});
      pos += body + 4;
      continue;
    }
    // The size field is damaged or the stream is truncated: report it, then look for the next
    // record whose checksum holds.
    if (body + 4 > left && body + 4 <= max_record)
      out->damage.push_back(corrupt("frame record" + at(pos) + ": truncated, claims " +
                                    std::to_string(body) + " bytes, " + std::to_string(left - 4) +
                                    " remain"));
    else
      out->damage.push_back(corrupt("frame record" + at(pos) + ": size field " +
                                    std::to_string(body) + " is impossible"));
    uint64_t next = pos + 1, size = 0;
    while (next < file.size() && !plausible(next, &size)) ++next;
    if (next >= file.size()) break;
    pos = next;
  }
  return Status::Ok();
}

}  // namespace ibrac
