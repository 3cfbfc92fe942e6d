// RangeEncoder: the encoder half of decoder/range_coder.h (same interface: bit() returns the
// bit it was given, so the shared model templates drive both). Carry propagation as in LZMA's
// range coder; the first output byte is always 0, which the decoder checks.
#pragma once

#include <cstdint>
#include <vector>

#include "decoder/range_coder.h"

namespace ibrac {

class RangeEncoder {
 public:
  int bit(Prob& prob, int b) {
    const uint32_t bound = (range_ >> kProbBits) * prob.p;
    if (b == 0) {
      range_ = bound;
      prob.p = static_cast<uint16_t>(prob.p + (((1u << kProbBits) - prob.p) >> kProbAdaptShift));
    } else {
      low_ += bound;
      range_ -= bound;
      prob.p = static_cast<uint16_t>(prob.p - (prob.p >> kProbAdaptShift));
    }
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shift_low();
    }
    return b;
  }

  int raw_bit(int b) {
    range_ >>= 1;
    if (b) low_ += range_;
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shift_low();
    }
    return b;
  }

  std::vector<uint8_t> finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    return std::move(out_);
  }

 private:
  void shift_low() {
    if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const uint8_t carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_.push_back(static_cast<uint8_t>(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<uint8_t>(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::vector<uint8_t> out_;
};

}  // namespace ibrac
