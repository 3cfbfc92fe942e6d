// Fuzz target: parse_sequence_header (docs/bitstream.md section 2).
//
// Last input byte: bit 0 set repairs the CRC-32 at bytes 76..79 first, so that mutations reach
// the field checks behind the checksum. A header that parses must write back to the same 80
// bytes (every field is range-checked, reserved bits are zero).
#include <cstring>

#include "decoder/bitstream.h"
#include "decoder/crc32.h"
#include "fuzz_support.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  if ((options & 1) && in.size() >= kSequenceHeaderSize) {
    const uint32_t crc = crc32(in.data(), kSequenceHeaderSize - 4);
    for (int i = 0; i < 4; ++i) in.mutable_data()[76 + i] = static_cast<uint8_t>(crc >> (8 * i));
  }
  SequenceHeader h;
  const Status s = parse_sequence_header(in.span(), &h);
  fuzz::expect_one_line(s);
  if (!s.ok()) return 0;
  const std::vector<uint8_t> again = write_sequence_header(h);
  IBRAC_FUZZ_EXPECT(again.size() == kSequenceHeaderSize, "header writes %zu bytes", again.size());
  IBRAC_FUZZ_EXPECT(std::memcmp(again.data(), in.data(), kSequenceHeaderSize) == 0,
                    "a parsed header does not write back to the same bytes");
  return 0;
}
