// Fuzz target: parse_frame_record (docs/bitstream.md section 3) against a fixed, valid sequence
// header, as a WebSocket client receives records one per message.
//
// Last input byte: bits 0..2 give max_references - 1; bit 3 repairs the CRC, bit 4 also the
// size field; bits 5..6 choose the image size; bit 7 makes the header version 1 (else 2). A record
// that parses must write back to the same bytes, and its payload must lie inside the record.
#include <cstring>

#include "decoder/bitstream.h"
#include "fuzz_support.h"
#include "stream_repair.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  SequenceHeader seq;
  static constexpr int kSizes[4][2] = {{48, 32}, {1, 1}, {8192, 8192}, {33, 7}};
  seq.width = kSizes[(options >> 5) & 3][0];
  seq.height = kSizes[(options >> 5) & 3][1];
  seq.bounds = Aabb{Vec3(-1, -1, -1), Vec3(1, 1, 1)};
  seq.tolerance = 0.02;
  seq.max_references = 1 + (options & 7);
  seq.version = (options & 128) ? 1 : kBitstreamVersion;
  if (options & 8) fuzz::repair_record(in.mutable_data(), in.size(), (options & 16) != 0);

  FrameHeader h;
  const uint64_t offset = 80 + (options & 7) * 1000;
  const Status s = parse_frame_record(in.span(), offset, seq, &h);
  fuzz::expect_one_line(s);
  if (!s.ok()) return 0;
  IBRAC_FUZZ_EXPECT(
      h.payload.data() >= in.data() && h.payload.data() + h.payload.size() <= in.data() + in.size(),
      "payload outside the record");
  IBRAC_FUZZ_EXPECT(h.camera.width == seq.width && h.camera.height == seq.height,
                    "camera size differs from the header's");
  const std::vector<uint8_t> again = write_frame_record(h, h.payload);
  IBRAC_FUZZ_EXPECT(
      again.size() == in.size() && std::memcmp(again.data(), in.data(), in.size()) == 0,
      "a parsed record does not write back to the same bytes");
  return 0;
}
