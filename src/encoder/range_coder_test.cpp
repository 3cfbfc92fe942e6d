// Round trips of the range coder and the signed-value model, including the extremes the
// models can see, and the encoder's known answer: the fixed symbols of
// decoder/range_coder_test_vectors.h code to exactly the committed bytes, which the decoder's own
// test (src/decoder/range_decoder_test.cpp) decodes back. The decoder on garbage and truncated
// payloads is tested there too.
#include <gtest/gtest.h>

#include <random>

#include "decoder/range_coder.h"
#include "decoder/range_coder_test_vectors.h"
#include "decoder/value_model.h"
#include "encoder/range_encoder.h"

namespace ibrac {
namespace {

TEST(RangeCoder, BitsRoundTripWithSkewedStatistics) {
  std::mt19937 rng(7);
  std::vector<int> bits(200000);
  for (size_t i = 0; i < bits.size(); ++i) bits[i] = (rng() % 100) < (i % 3 == 0 ? 3 : 60);
  RangeEncoder enc;
  Prob pe[3];
  for (size_t i = 0; i < bits.size(); ++i) enc.bit(pe[i % 3], bits[i]);
  const std::vector<uint8_t> bytes = enc.finish();
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes[0], 0);
  RangeDecoder dec(bytes.data(), bytes.size());
  Prob pd[3];
  for (size_t i = 0; i < bits.size(); ++i) ASSERT_EQ(dec.bit(pd[i % 3]), bits[i]) << "bit " << i;
  EXPECT_FALSE(dec.failed());
  // Skewed bits must cost far less than one bit each.
  EXPECT_LT(bytes.size() * 8, bits.size() * 0.9);
}

TEST(RangeCoder, SignedValuesRoundTripIncludingExtremes) {
  std::vector<int> values = {0, 1, -1, 2, -2, 127, -128, 255, -255, 65534, -65534, 3, 0, 0};
  std::mt19937 rng(3);
  for (int i = 0; i < 5000; ++i) values.push_back(static_cast<int>(rng() % 601) - 300);
  RangeEncoder enc;
  SignedModel me;
  bool bad = false;
  for (int v : values) ASSERT_EQ(code_signed(enc, me, v, &bad), v);
  ASSERT_FALSE(bad);
  const std::vector<uint8_t> bytes = enc.finish();
  RangeDecoder dec(bytes.data(), bytes.size());
  SignedModel md;
  for (size_t i = 0; i < values.size(); ++i)
    ASSERT_EQ(code_signed(dec, md, 0, &bad), values[i]) << i;
  EXPECT_FALSE(bad);
  EXPECT_FALSE(dec.failed());
}

TEST(RangeCoder, FixedSymbolsEncodeToTheCommittedBytes) {
  using testing::CoderSymbol;
  RangeEncoder enc;
  Prob probs[testing::kCoderTestContexts];
  SignedModel models[2];
  bool bad = false;
  for (const CoderSymbol& s : testing::coder_test_symbols()) {
    if (s.kind == CoderSymbol::kBit)
      enc.bit(probs[s.context], s.value);
    else if (s.kind == CoderSymbol::kRawBit)
      enc.raw_bit(s.value);
    else
      code_signed(enc, models[s.context], s.value, &bad);
  }
  EXPECT_FALSE(bad);
  EXPECT_EQ(enc.finish(), testing::kCoderTestBytes);
}

}  // namespace
}  // namespace ibrac
