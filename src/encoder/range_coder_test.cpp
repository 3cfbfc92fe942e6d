// Round trips of the range coder and the signed-value model, including the extremes the
// models can see, and the decoder's behaviour on truncated or garbage payloads.
#include <gtest/gtest.h>

#include <random>

#include "decoder/range_coder.h"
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

TEST(RangeCoder, TruncatedPayloadIsReported) {
  RangeEncoder enc;
  SignedModel me;
  bool bad = false;
  for (int i = 0; i < 1000; ++i) code_signed(enc, me, (i * 37) % 200 - 100, &bad);
  std::vector<uint8_t> bytes = enc.finish();
  bytes.resize(bytes.size() / 2);
  RangeDecoder dec(bytes.data(), bytes.size());
  SignedModel md;
  for (int i = 0; i < 1000; ++i) code_signed(dec, md, 0, &bad);
  EXPECT_TRUE(dec.failed());
}

TEST(RangeCoder, GarbageNeverLoopsOrOverflowsThePrefix) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> bytes(64);
    for (auto& b : bytes) b = static_cast<uint8_t>(rng());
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

TEST(RangeCoder, NonZeroFirstByteIsRejected) {
  const uint8_t bytes[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  RangeDecoder dec(bytes, sizeof bytes);
  EXPECT_TRUE(dec.failed());
}

}  // namespace
}  // namespace ibrac
