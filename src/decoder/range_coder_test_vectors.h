// A fixed symbol sequence for the range coder and the signed-value model (bitstream.md 5.1,
// 5.2), and the bytes it codes to. The encoder's test (src/encoder/range_coder_test.cpp) checks
// that encoding the sequence gives exactly these bytes, the decoder's
// (src/decoder/range_decoder_test.cpp) that decoding the bytes gives back the sequence: together
// they freeze the coder, as tests/vectors/ freezes the whole stream. The bytes were computed
// once with the encoder of version 1 and must not change while version 1 is decodable.
#pragma once

#include <cstdint>
#include <vector>

namespace ibrac::testing {

struct CoderSymbol {
  enum Kind : uint8_t { kBit, kRawBit, kSigned } kind;
  int context;  // kBit: which of kCoderTestContexts probabilities; kSigned: which model
  int value;
};

inline constexpr int kCoderTestContexts = 3;

// Adaptive bits in three contexts with different statistics, raw bits, and signed values from
// 0 to the largest magnitudes the model carries, in two models; interleaved, as the codecs use
// them. A fixed linear congruential sequence, so that the list is the same everywhere.
inline std::vector<CoderSymbol> coder_test_symbols() {
  std::vector<CoderSymbol> s;
  uint32_t state = 12345;
  auto next = [&state] {
    state = state * 1103515245u + 12345u;
    return (state >> 16) & 0x7FFFu;
  };
  const int extremes[] = {0,   1,    -1,   2,     -2,    3,      127,    -128,
                          255, -255, 4095, -4096, 65535, -65535, 262143, -262143};
  for (int i = 0; i < 160; ++i) {
    const int ctx = i % kCoderTestContexts;
    const int percent_ones = ctx == 0 ? 5 : ctx == 1 ? 50 : 90;
    s.push_back({CoderSymbol::kBit, ctx, static_cast<int>(next() % 100) < percent_ones});
    if (i % 10 == 3) s.push_back({CoderSymbol::kRawBit, 0, static_cast<int>(next() & 1u)});
    if (i % 5 == 1) {
      const int k = i / 5;
      const int v = k < 16 ? extremes[k] : static_cast<int>(next() % 61) - 30;
      s.push_back({CoderSymbol::kSigned, k % 2, v});
    }
  }
  return s;
}

inline const std::vector<uint8_t> kCoderTestBytes = {
    0x00, 0x37, 0x7f, 0x80, 0xb6, 0xf5, 0x14, 0x0b, 0x34, 0xa6, 0x9e, 0x38, 0x8d, 0xd2,
    0xd0, 0xef, 0x5b, 0xed, 0x7b, 0x2d, 0xa8, 0x18, 0x89, 0xa2, 0x3a, 0xc3, 0x00, 0x73,
    0xb8, 0x46, 0x26, 0x2b, 0x82, 0xd7, 0x64, 0x1f, 0x84, 0x01, 0x31, 0x79, 0xa3, 0x8c,
    0x64, 0x84, 0x8e, 0x4b, 0xe8, 0x87, 0x58, 0xca, 0xa1, 0x06, 0x24, 0x13, 0x85, 0xb4,
    0x5d, 0xbd, 0x3f, 0x21, 0x82, 0x1e, 0xa1, 0x26, 0x60, 0x29, 0x60,
};

}  // namespace ibrac::testing
