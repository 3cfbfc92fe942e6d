// SignedModel: adaptive binarization of one signed integer (a prediction error).
//
// A value v is coded as: zero flag; sign; then |v| >= 1 as an Elias-gamma code (prefix: n =
// floor(log2 |v|) ones and a zero; suffix: the n bits below the leading one), every prefix bit
// adaptive, the two most significant suffix bits adaptive per prefix length and the rest
// equiprobable (bitstream.md, section 5.2). The decoder bounds the prefix, so a corrupt
// payload cannot make it loop or produce values outside the declared range.
#pragma once

#include <cstdint>

#include "decoder/range_coder.h"

namespace ibrac {

inline constexpr int kMaxPrefix = 18;  // magnitudes below 2^18: enough for 16-bit depth codes

struct SignedModel {
  Prob zero;
  Prob sign;
  Prob prefix[kMaxPrefix + 1];
  Prob suffix[kMaxPrefix + 1][3];  // [length][tree node of the two top bits]
};

// Codes `value` (encoder) or returns the decoded value (decoder). `corrupt` is set when a
// decoder meets a prefix longer than kMaxPrefix; the returned value is then 0.
template <class C>
int code_signed(C& c, SignedModel& m, int value, bool* corrupt) {
  if (c.bit(m.zero, value == 0 ? 1 : 0)) return 0;
  const int negative = c.bit(m.sign, value < 0 ? 1 : 0);
  const uint32_t x = static_cast<uint32_t>(value < 0 ? -value : value);  // >= 1 when encoding
  int n = 0;  // x has n + 1 significant bits
  while ((x >> (n + 1)) != 0) ++n;
  // Unary prefix: n ones then a zero.
  int len = 0;
  while (true) {
    if (len > kMaxPrefix - 1) {
      *corrupt = true;
      return 0;
    }
    const int more = c.bit(m.prefix[len], len < n ? 1 : 0);
    if (!more) break;
    ++len;
  }
  uint32_t y = 1;
  for (int i = len - 1; i >= 0; --i) {
    const int top = len - 1 - i;  // 0 for the most significant suffix bit
    const int want = static_cast<int>((x >> i) & 1u);
    int b;
    if (top == 0) {
      b = c.bit(m.suffix[len][0], want);
    } else if (top == 1) {
      b = c.bit(m.suffix[len][1 + (y & 1u)], want);
    } else {
      b = c.raw_bit(want);
    }
    y = (y << 1) | static_cast<uint32_t>(b);
  }
  const int magnitude = static_cast<int>(y);
  return negative ? -magnitude : magnitude;
}

}  // namespace ibrac
