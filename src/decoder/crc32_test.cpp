// CRC-32 of every frame record (bitstream.md 1, 3.3): the known answers of the IEEE 802.3
// reflected polynomial, as zlib's crc32() gives them.
#include "decoder/crc32.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace ibrac {
namespace {

uint32_t crc_of(const char* text) {
  return crc32(reinterpret_cast<const uint8_t*>(text), std::strlen(text));
}

TEST(Crc32, KnownAnswers) {
  EXPECT_EQ(crc_of("123456789"), 0xCBF43926u);  // the check value of CRC-32/ISO-HDLC
  EXPECT_EQ(crc_of(""), 0u);
  EXPECT_EQ(crc_of("a"), 0xE8B7BE43u);
  EXPECT_EQ(crc_of("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  const std::vector<uint8_t> zeros(32, 0);
  EXPECT_EQ(crc32(zeros.data(), zeros.size()), 0x190A55ADu);
}

TEST(Crc32, ContinuesAcrossPieces) {
  const char* text = "123456789";
  const auto* bytes = reinterpret_cast<const uint8_t*>(text);
  for (size_t split = 0; split <= 9; ++split)
    EXPECT_EQ(crc32(bytes + split, 9 - split, crc32(bytes, split)), 0xCBF43926u) << split;
}

}  // namespace
}  // namespace ibrac
