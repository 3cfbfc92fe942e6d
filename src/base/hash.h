// Frame hash: FNV-1a 64 over a frame's RGB8 bytes in scan order (r, g, b per pixel).
// Encoder, native decoder and WebAssembly decoder print the same function, so anyone can check
// that they agree (`--hashes`). Not cryptographic; it only has to catch a differing pixel.
#pragma once

#include <cstdint>
#include <string>

#include "base/image.h"

namespace ibrac {

inline uint64_t fnv1a64(const uint8_t* data, size_t n, uint64_t h = 0xcbf29ce484222325ull) {
  for (size_t i = 0; i < n; ++i) {
    h ^= data[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

inline uint64_t frame_hash(const ColorImage& img) {
  static_assert(sizeof(Rgb8) == 3);
  return fnv1a64(reinterpret_cast<const uint8_t*>(img.pixels.data()), img.pixels.size() * 3);
}

inline std::string hex64(uint64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[i] = digits[v & 15];
  return s;
}

}  // namespace ibrac
