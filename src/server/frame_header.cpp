#include "server/frame_header.h"

#include <charconv>
#include <cstring>

#include "base/check.h"
#include "decoder/little_endian.h"
#include "server/access.h"

namespace ibrac::server {
namespace {

void put_f32(std::vector<uint8_t>& b, double v) {
  const float f = static_cast<float>(v);
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  put_u32(b, bits);
}

uint8_t kind_code(FrameKind k) {
  switch (k) {
    case FrameKind::kDerived:
      return 0;
    case FrameKind::kExact:
      return 1;
    case FrameKind::kVideo:
      return 2;
  }
  return 0;
}

// The hash travels as the 64-bit number its 16 hex digits spell (section 3.3).
uint64_t hash_value(const std::string& hex) {
  uint64_t v = 0;
  const auto r = std::from_chars(hex.data(), hex.data() + hex.size(), v, 16);
  IBRAC_CHECK(r.ec == std::errc() && r.ptr == hex.data() + hex.size() && hex.size() == 16);
  return v;
}

uint32_t clamp_u32(size_t v) {
  return v > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(v);
}

}  // namespace

bool client_wants_binary_frame_header(std::string_view target) {
  const std::optional<std::string_view> v = query_value(target, "frame_header");
  return v && *v == "binary";
}

bool client_wants_hash_after(std::string_view target) {
  const std::optional<std::string_view> v = query_value(target, "frame_hash");
  return v && *v == "after" && client_wants_binary_frame_header(target);
}

std::vector<uint8_t> binary_hash_message(uint32_t frame, const std::string& hash) {
  std::vector<uint8_t> b;
  b.reserve(kHashMessageBytes);
  put_u8(b, kHashMessageBytes);
  put_u8(b, kFrameKindHash);
  put_u8(b, 0);  // flags
  put_u8(b, 0);  // reserved
  put_u32(b, frame);
  put_u64(b, hash_value(hash));
  return b;
}

std::vector<uint8_t> binary_frame_message(const FrameInfo& f, const std::vector<uint8_t>& records) {
  const bool eye = f.kind == FrameKind::kVideo;
  const uint8_t size = kFrameHeaderBytes + (eye ? kFrameHeaderEyeBytes : 0);
  uint8_t flags = 0;
  if (f.stats.type == FrameType::kPredicted) flags |= kFrameHeaderFlagP;
  if (f.key) flags |= kFrameHeaderFlagKey;
  if (f.id) flags |= kFrameHeaderFlagId;
  if (eye) flags |= kFrameHeaderFlagEye;
  if (f.hash_follows) flags |= kFrameHeaderFlagHashFollows;

  std::vector<uint8_t> b;
  b.reserve(size + records.size());
  put_u8(b, size);
  put_u8(b, kind_code(f.kind));
  put_u8(b, flags);
  put_u8(b, 0);  // reserved
  put_u32(b, f.stats.frame);
  // Request ids are integers below 2^53 (section 1), exact in a binary64, which JavaScript
  // reads without a BigInt.
  put_f64(b, f.id ? static_cast<double>(*f.id) : 0.0);
  put_u64(b, f.hash_follows ? 0 : hash_value(f.hash));
  put_u32(b, f.stats.residual_pixels);
  put_u32(b, clamp_u32(f.depth_bytes));
  put_f32(b, f.rendered_fraction);
  put_f32(b, f.stats.encode_ms);
  put_f32(b, f.stats.ri_ms);
  put_f32(b, f.stats.rm_ms);
  put_f32(b, f.stats.entropy_ms);
  put_f32(b, f.video_encode_ms);
  put_f64(b, f.view.azimuth);
  put_f64(b, f.view.elevation);
  put_f64(b, f.view.distance);
  put_f64(b, f.view.fov);
  put_f64(b, f.view.target.x);
  put_f64(b, f.view.target.y);
  put_f64(b, f.view.target.z);
  IBRAC_CHECK(b.size() == kFrameHeaderBytes);
  if (eye) {
    put_f64(b, f.eye.x);
    put_f64(b, f.eye.y);
    put_f64(b, f.eye.z);
  }
  b.insert(b.end(), records.begin(), records.end());
  return b;
}

}  // namespace ibrac::server
