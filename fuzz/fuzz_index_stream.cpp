// Fuzz target: index_stream, the split of a whole .ibrac file into frame records that survives
// damage (docs/bitstream.md section 8).
//
// Last input byte: bit 0 repairs the header's CRC, bit 1 every record's CRC in order. On
// success the records must be in order, inside the file and not overlapping, and each must be a
// record parse_frame_record can be asked about (which then must not crash either).
#include "decoder/bitstream.h"
#include "fuzz_support.h"
#include "stream_repair.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  if (options & 2)
    fuzz::repair_stream(in.mutable_data(), in.size());
  else if (options & 1)
    fuzz::repair_sequence_header(in.mutable_data(), in.size());

  StreamIndex index;
  const Status s = index_stream(in.span(), &index);
  fuzz::expect_one_line(s);
  if (!s.ok()) return 0;
  uint64_t end = kSequenceHeaderSize;
  for (const RecordSpan& r : index.frames) {
    IBRAC_FUZZ_EXPECT(r.offset >= end, "record at %llu overlaps the previous one",
                      static_cast<unsigned long long>(r.offset));
    IBRAC_FUZZ_EXPECT(r.bytes.data() == in.data() + r.offset, "record span is not at its offset");
    IBRAC_FUZZ_EXPECT(
        r.bytes.size() >= 4 + kFrameFixedSize && r.offset + r.bytes.size() <= in.size(),
        "record at %llu has an impossible size", static_cast<unsigned long long>(r.offset));
    end = r.offset + r.bytes.size();
    FrameHeader h;
    fuzz::expect_one_line(parse_frame_record(r.bytes, r.offset, index.header, &h));
  }
  for (const Status& d : index.damage) {
    IBRAC_FUZZ_EXPECT(!d.ok(), "a damage entry is not an error");
    fuzz::expect_one_line(d);
  }
  return 0;
}
