// Fuzz target: the video stream (docs/video-stream.md): index_video_stream, the split of a whole
// file into compact records that survives damage (section 5), then every record through
// parse_video_record and every `preview depth` and `exact` payload through its decoder (capped
// at 256 x 256 pixels).
//
// Last input byte: bit 0 repairs the header's CRC, bit 1 also every record's CRC (walking the
// records as section 3 lays them out, as far as they parse). On success the records must be in
// in order, inside the file, and each must parse or give a one-line error.
#include "base/image.h"
#include "decoder/crc32.h"
#include "decoder/video_stream.h"
#include "fuzz_support.h"

using namespace ibrac;

namespace {

void put_crc(uint8_t* at, uint32_t c) {
  for (int i = 0; i < 4; ++i) at[i] = static_cast<uint8_t>(c >> (8 * i));
}

// Reads a LEB128 of at most 5 bytes; false if it runs out.
bool leb(const uint8_t* b, size_t n, size_t* p, uint64_t* v) {
  *v = 0;
  for (int i = 0; i < kMaxLeb128Bytes && *p < n; ++i) {
    const uint8_t x = b[(*p)++];
    *v |= static_cast<uint64_t>(x & 0x7F) << (7 * i);
    if (!(x & 0x80)) return true;
  }
  return false;
}

void repair_records(uint8_t* b, size_t n) {
  size_t pos = kSequenceHeaderSize;
  while (pos + 2 < n) {
    const uint8_t kind = b[pos];
    size_t p = pos + 2;
    uint64_t frame = 0, size = 0;
    if (!leb(b, n, &p, &frame) || !leb(b, n, &p, &size)) return;
    const size_t fields = kind == 1 ? 104 : kind == 4 ? 106 : 0;
    if (size > n || p + fields + size + 4 > n) return;
    const size_t crc_at = p + fields + size;
    put_crc(b + crc_at, crc32(b + pos, crc_at - pos));
    pos = crc_at + 4;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  if ((options & 3) && in.size() >= kSequenceHeaderSize)
    put_crc(in.mutable_data() + 76, crc32(in.data(), 76));
  if ((options & 2) && in.size() >= kSequenceHeaderSize)
    repair_records(in.mutable_data(), in.size());

  VideoStreamIndex index;
  const Status s = index_video_stream(in.span(), &index);
  fuzz::expect_one_line(s);
  if (!s.ok()) return 0;
  // Offsets grow strictly; a damaged record listed with its claimed extent may overlap the
  // next one (section 5 resumes inside it).
  uint64_t previous = 0;
  const bool small = static_cast<uint64_t>(index.header.width) * index.header.height <= 256 * 256;
  for (const RecordSpan& r : index.records) {
    IBRAC_FUZZ_EXPECT(r.offset >= kSequenceHeaderSize && r.offset + r.bytes.size() <= in.size(),
                      "record at %llu lies outside the file",
                      static_cast<unsigned long long>(r.offset));
    IBRAC_FUZZ_EXPECT(r.bytes.data() == in.data() + r.offset, "record span is not at its offset");
    IBRAC_FUZZ_EXPECT(r.offset > previous, "records out of order");
    previous = r.offset;
    VideoRecord rec;
    const Status p = parse_video_record(r.bytes, r.offset, index.header, &rec);
    fuzz::expect_one_line(p);
    if (!p.ok() || !small) continue;
    if (rec.type == VideoRecordType::kPreviewDepth) {
      std::vector<uint16_t> depth;
      const Status d =
          decode_preview_depth(index.header, rec.depth_format, rec.payload, "f", &depth);
      fuzz::expect_one_line(d);
      if (d.ok())
        IBRAC_FUZZ_EXPECT(depth.size() == static_cast<size_t>(index.header.width) *
                                              static_cast<size_t>(index.header.height),
                          "decoded depth has the wrong size");
    } else if (rec.type == VideoRecordType::kExact) {
      ColorImage color;
      std::vector<uint16_t> depth;
      fuzz::expect_one_line(decode_exact_frame(index.header, rec.payload, "f", &color, &depth));
    }
  }
  for (const Status& d : index.damage) {
    IBRAC_FUZZ_EXPECT(!d.ok(), "a damage entry is not an error");
    fuzz::expect_one_line(d);
  }
  return 0;
}
