// The byte order of both stream formats (docs/bitstream.md section 1): integers little-endian,
// f64 as IEEE 754 binary64 in little-endian order. The one family of helpers that writes
// (put_*, appending to a buffer) and reads (load_*, from bytes known to be there) them;
// ByteReader reads untrusted buffers through load_*.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace ibrac {

inline void put_u8(std::vector<uint8_t>& b, uint8_t v) {
  b.push_back(v);
}
inline void put_u16(std::vector<uint8_t>& b, uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
inline void put_u32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
inline void put_u64(std::vector<uint8_t>& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
// memcpy, not std::bit_cast: the WebAssembly build's libc++ has none.
inline void put_f64(std::vector<uint8_t>& b, double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_u64(b, bits);
}

inline uint16_t load_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
inline uint32_t load_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

}  // namespace ibrac
