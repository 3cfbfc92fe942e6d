#include "decoder/bitstream.h"

#include "decoder/byte_reader.h"
#include "decoder/magnification.h"
#include "decoder/near_quantizer.h"
#include "decoder/record_framing.h"

namespace ibrac {
namespace {

// Section 2: the .ibrac header's own fields, after the common ones (record_framing.h).
constexpr size_t kToleranceAt = framing::header_at::kFormatFields;
constexpr size_t kMaxReferencesAt = kToleranceAt + 8;
constexpr size_t kHeaderFlagsAt =
    kMaxReferencesAt + 1;  // flags, then near and magnification (version 2)
constexpr size_t kNearAt = kHeaderFlagsAt + 1;
constexpr size_t kMagnificationAt = kNearAt + 1;
// Section 3.1: a frame record's flags; every other bit is reserved.
constexpr uint8_t kStoreFlag = 1;
constexpr uint8_t kHiddenFlag = 2;         // version 2 (section 3.4)
constexpr uint8_t kExactFlag = 4;          // version 2 (section 5.5)
constexpr uint8_t kViewDependentFlag = 8;  // version 2 (section 5.6)

// The flag bits a frame record of this version may set.
uint8_t frame_flags_of(uint16_t version) {
  return version >= 2 ? kStoreFlag | kHiddenFlag | kExactFlag | kViewDependentFlag : kStoreFlag;
}

std::string at(uint64_t offset) {
  return " at byte " + std::to_string(offset);
}

// Section 3.3, the second step: the fields that say what kind of frame this is.
Status check_frame_kind(const SequenceHeader& seq, const framing::RecordFields& h, uint8_t nrefs,
                        uint64_t offset) {
  if (h.type != static_cast<uint8_t>(FrameType::kIntra) &&
      h.type != static_cast<uint8_t>(FrameType::kPredicted))
    return corrupt("frame record" + at(offset + framing::record_at::kFrameType) +
                   ": unknown frame type " + std::to_string(h.type));
  if (h.flags & ~frame_flags_of(seq.version))
    return corrupt("frame record" + at(offset + framing::record_at::kFlags) +
                   ": reserved flag bits set");
  const bool store = h.flags & kStoreFlag;
  if ((h.flags & kHiddenFlag) && !store)
    return corrupt("frame record" + at(offset + framing::record_at::kFlags) +
                   ": a hidden frame that is not stored");
  if ((h.flags & kViewDependentFlag) && !store)
    return corrupt("frame record" + at(offset + framing::record_at::kFlags) +
                   ": a view-dependent plane in a frame that is not stored");
  if (store ? h.store_slot >= seq.max_references : h.store_slot != kNoSlot)
    return corrupt("frame record" + at(offset + framing::record_at::kStoreSlot) + ": store slot " +
                   std::to_string(h.store_slot) + " is invalid");
  const bool intra = h.type == static_cast<uint8_t>(FrameType::kIntra);
  if (intra ? nrefs != 0 : (nrefs < 1 || nrefs > seq.max_references))
    return corrupt("frame record" + at(offset + framing::record_at::kReferenceCount) + ": " +
                   std::to_string(nrefs) + " references for a " +
                   frame_type_name(static_cast<FrameType>(h.type)) + "-frame");
  if (!intra && nrefs != 1 && seq.version < 2)
    return unsupported("frame record" + at(offset + framing::record_at::kReferenceCount) +
                       ": several references per frame are not in version 1");
  return Status::Ok();
}

// Section 3.2, version 2: each slot at most once in a frame's list.
Status check_distinct_slots(const framing::RecordFields& f, uint64_t offset) {
  for (size_t k = 1; k < f.references.size(); ++k)
    for (size_t j = 0; j < k; ++j)
      if (f.references[k].slot == f.references[j].slot)
        return corrupt(
            "frame record" +
            at(offset + framing::record_at::kReferences + framing::kReferenceNameBytes * k) +
            ": slot " + std::to_string(f.references[k].slot) + " named twice");
  return Status::Ok();
}

// Section 8: the frame_type and flags a record of each version can start with.
bool plausible_frame_kind(uint8_t type, uint8_t flags, uint8_t allowed_flags) {
  return (type == static_cast<uint8_t>(FrameType::kIntra) ||
          type == static_cast<uint8_t>(FrameType::kPredicted)) &&
         (flags & ~allowed_flags) == 0;
}
bool plausible_v1_frame_kind(uint8_t type, uint8_t flags) {
  return plausible_frame_kind(type, flags, frame_flags_of(1));
}
bool plausible_v2_frame_kind(uint8_t type, uint8_t flags) {
  return plausible_frame_kind(type, flags, frame_flags_of(2));
}

}  // namespace

std::vector<uint8_t> write_sequence_header(const SequenceHeader& h) {
  std::vector<uint8_t> b;
  b.reserve(kSequenceHeaderSize);
  framing::put_header_common(b, kMagic, h.version,
                             {h.width, h.height, h.bounds, h.background, h.depth_bits});
  put_f64(b, h.tolerance);
  put_u8(b, static_cast<uint8_t>(h.max_references));
  put_u8(b, 0);  // flags
  put_u8(b, static_cast<uint8_t>(h.near));
  put_u8(b, static_cast<uint8_t>(h.magnification));
  framing::put_header_crc(b);
  return b;
}

// Section 2.
Status parse_sequence_header(std::span<const uint8_t> bytes, SequenceHeader* out) {
  framing::HeaderCommon common;
  ByteReader r(bytes);
  IBRAC_RETURN_IF_ERROR(framing::parse_header_common(
      bytes, kMagic, kOldestBitstreamVersion, kBitstreamVersion, "ibrac stream", &common, &r));
  SequenceHeader h;
  h.version = common.version;
  h.width = common.width;
  h.height = common.height;
  h.bounds = common.bounds;
  h.background = common.background;
  h.depth_bits = common.depth_bits;
  h.tolerance = r.f64();
  if (!(h.tolerance > 0 && h.tolerance <= 1))
    return corrupt("sequence header: tolerance" + at(kToleranceAt) + " is not in (0, 1]");
  h.max_references = r.u8();
  if (h.max_references < 1 || h.max_references > kMaxReferences)
    return limit_exceeded("sequence header: max_references " + std::to_string(h.max_references) +
                          at(kMaxReferencesAt) + " is outside 1.." +
                          std::to_string(kMaxReferences));
  const uint8_t flags = r.u8();
  const uint8_t near = r.u8();
  const uint8_t magnification = r.u8();
  if (flags != 0 || (h.version < 2 && (near != 0 || magnification != 0)))
    return corrupt("sequence header: reserved bits at bytes " + std::to_string(kHeaderFlagsAt) +
                   ".." + std::to_string(framing::header_at::kCrc - 1) + " are not zero");
  // Section 2 (version 2): the near-lossless bound of section 5.5.
  if (near > kMaxNear)
    return limit_exceeded("sequence header: near " + std::to_string(near) + at(kNearAt) +
                          " is above " + std::to_string(kMaxNear));
  h.near = near;
  // Section 2 (version 2): the magnification limit of section 6.9, 0 or at least 1.
  if (magnification != 0 && magnification < kMinMagnificationLimit)
    return corrupt("sequence header: magnification " + std::to_string(magnification) +
                   at(kMagnificationAt) + " is below " + std::to_string(kMinMagnificationLimit) +
                   " (a limit under 1)");
  h.magnification = magnification;
  *out = h;
  return Status::Ok();
}

uint64_t max_frame_record_size(const SequenceHeader& seq) {
  return framing::max_record_size(seq.width, seq.height);
}

std::vector<uint8_t> write_frame_record(const FrameHeader& h, std::span<const uint8_t> payload) {
  framing::RecordFields f;
  f.type = static_cast<uint8_t>(h.type);
  f.flags = (h.store ? kStoreFlag : 0) | (h.hidden ? kHiddenFlag : 0) | (h.exact ? kExactFlag : 0) |
            (h.view_dependent ? kViewDependentFlag : 0);
  f.store_slot = h.store ? h.store_slot : kNoSlot;
  f.frame_number = h.frame_number;
  f.camera = h.camera;
  f.references = h.references;
  return framing::write_record(f, payload);
}

// Section 3.
Status parse_frame_record(std::span<const uint8_t> record, uint64_t offset,
                          const SequenceHeader& seq, FrameHeader* out) {
  framing::RecordFields f;
  IBRAC_RETURN_IF_ERROR(framing::parse_record(
      record, offset, seq.width, seq.height, seq.max_references,
      [&seq](const framing::RecordFields& h, uint8_t nrefs, uint64_t where) {
        return check_frame_kind(seq, h, nrefs, where);
      },
      &f));
  IBRAC_RETURN_IF_ERROR(check_distinct_slots(f, offset));
  FrameHeader h;
  h.type = static_cast<FrameType>(f.type);
  h.store = f.flags & kStoreFlag;
  h.exact = f.flags & kExactFlag;
  h.hidden = f.flags & kHiddenFlag;
  h.view_dependent = f.flags & kViewDependentFlag;
  h.store_slot = f.store_slot;
  h.frame_number = f.frame_number;
  h.camera = f.camera;
  h.references = std::move(f.references);
  h.payload = f.payload;
  *out = std::move(h);
  return Status::Ok();
}

// Section 8.
Status index_stream(std::span<const uint8_t> file, StreamIndex* out) {
  IBRAC_RETURN_IF_ERROR(parse_sequence_header(file, &out->header));
  framing::split_records(
      file, max_frame_record_size(out->header),
      out->header.version >= 2 ? plausible_v2_frame_kind : plausible_v1_frame_kind, &out->frames,
      &out->damage);
  return Status::Ok();
}

}  // namespace ibrac
