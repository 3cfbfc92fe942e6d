// The range decoder and the signed-value model on committed bytes (bitstream.md 5.1, 5.2):
// kCoderTestBytes decode to the fixed symbol sequence of range_coder_test_vectors.h, and damaged
// or garbage payloads are reported, never loop, and never give values out of range.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "decoder/range_coder.h"
#include "decoder/range_coder_test_vectors.h"
#include "decoder/value_model.h"

namespace ibrac {
namespace {

using testing::CoderSymbol;
using testing::kCoderTestBytes;

// Decodes `bytes` as the symbol sequence's kinds and contexts; the values it read.
std::vector<int> decode_symbols(const std::vector<uint8_t>& bytes, bool* failed, bool* corrupt) {
  RangeDecoder dec(bytes.data(), bytes.size());
  Prob probs[testing::kCoderTestContexts];
  SignedModel models[2];
  std::vector<int> values;
  *corrupt = false;
  for (const CoderSymbol& s : testing::coder_test_symbols()) {
    if (s.kind == CoderSymbol::kBit)
      values.push_back(dec.bit(probs[s.context]));
    else if (s.kind == CoderSymbol::kRawBit)
      values.push_back(dec.raw_bit());
    else
      values.push_back(code_signed(dec, models[s.context], 0, corrupt));
  }
  *failed = dec.failed();
  return values;
}

TEST(RangeDecoder, CommittedBytesDecodeToTheFixedSymbols) {
  const std::vector<CoderSymbol> symbols = testing::coder_test_symbols();
  ASSERT_EQ(symbols.size(), 208u);
  bool failed = true, corrupt = true;
  const std::vector<int> values = decode_symbols(kCoderTestBytes, &failed, &corrupt);
  for (size_t i = 0; i < symbols.size(); ++i) EXPECT_EQ(values[i], symbols[i].value) << i;
  EXPECT_FALSE(failed);
  EXPECT_FALSE(corrupt);
}

TEST(RangeDecoder, TruncatedBytesAreReported) {
  std::vector<uint8_t> bytes = kCoderTestBytes;
  bytes.resize(bytes.size() / 2);
  bool failed = false, corrupt = false;
  decode_symbols(bytes, &failed, &corrupt);
  EXPECT_TRUE(failed);
}

TEST(RangeDecoder, NonZeroFirstByteIsRejected) {
  const uint8_t bytes[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  RangeDecoder dec(bytes, sizeof bytes);
  EXPECT_TRUE(dec.failed());
  std::vector<uint8_t> vector = kCoderTestBytes;
  vector[0] = 0x80;
  bool failed = false, corrupt = false;
  decode_symbols(vector, &failed, &corrupt);
  EXPECT_TRUE(failed);
}

TEST(RangeDecoder, GarbageNeverLoopsOrOverflowsThePrefix) {
  uint32_t state = 11;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> bytes(64);
    for (auto& b : bytes) {
      state = state * 1103515245u + 12345u;
      b = static_cast<uint8_t>(state >> 16);
    }
    bytes[0] = 0;
    if (trial % 2) std::fill(bytes.begin() + 1, bytes.end(), 0xFF);  // all-ones: longest prefixes
    RangeDecoder dec(bytes.data(), bytes.size());
    SignedModel md;
    bool bad = false;
    for (int i = 0; i < 500 && !bad; ++i) {
      const int v = code_signed(dec, md, 0, &bad);
      ASSERT_LT(std::abs(v), 1 << kMaxPrefix);
    }
  }
}

}  // namespace
}  // namespace ibrac
