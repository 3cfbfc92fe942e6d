// Checksum repair for the stream fuzz targets. Random mutations of an .ibrac stream almost
// always break a CRC-32, and the parsers rightly stop there; repairing the checksums (and, where
// asked, the size fields) after mutating lets the fuzzer reach the field checks, the range
// decoder and R_I behind them. Layouts: docs/bitstream.md sections 2 and 3.
#pragma once

#include <cstddef>
#include <cstdint>

#include "decoder/bitstream.h"
#include "decoder/crc32.h"

namespace ibrac::fuzz {

inline uint32_t get_u32(const uint8_t* p) {
  return uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
}
inline void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

// Section 2: the CRC at bytes 76..79 covers bytes 0..75.
inline void repair_sequence_header(uint8_t* p, size_t n) {
  if (n >= kSequenceHeaderSize) put_u32(p + 76, crc32(p, kSequenceHeaderSize - 4));
}

// Section 3: one record of n bytes; the CRC in its last 4 bytes covers everything after the size
// field. With fix_size the size field is set to n - 4 first.
inline void repair_record(uint8_t* p, size_t n, bool fix_size) {
  if (n < 8) return;
  if (fix_size) put_u32(p, static_cast<uint32_t>(n - 4));
  put_u32(p + n - 4, crc32(p + 4, n - 8));
}

// The header and then each record whose size field fits what is left, in order, as a decoder
// would walk a whole file. Stops at the first size field that does not fit.
inline void repair_stream(uint8_t* p, size_t n) {
  repair_sequence_header(p, n);
  size_t pos = kSequenceHeaderSize;
  while (pos + 8 <= n) {
    const uint64_t body = get_u32(p + pos);
    if (body < kFrameFixedSize || body + 4 > n - pos) break;
    repair_record(p + pos, static_cast<size_t>(body + 4), false);
    pos += static_cast<size_t>(body + 4);
  }
}

}  // namespace ibrac::fuzz
