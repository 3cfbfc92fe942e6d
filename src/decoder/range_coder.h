// Adaptive binary range coder, decoder half, and the symmetric coding interface.
//
// The coder is integer-only (bitstream.md, section 5), so the native and WebAssembly decoders
// agree with the encoder by construction. Modeling code is written once, as templates over a
// coder `C` with `int C::bit(Prob&, int bit)` that returns the bit: the encoder passes the bit
// it writes, the decoder ignores the argument and returns the bit it reads. Encoder and decoder
// therefore cannot drift apart in their use of contexts.
//
// Reading past the payload does not fail at once: it yields zero bytes and sets a sticky flag
// (as dav1d's bit reader does), which the caller checks once per frame.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ibrac {

// Probability of a 0 bit, in units of 1/2048.
struct Prob {
  uint16_t p = 1024;
};

inline constexpr int kProbBits = 11;
inline constexpr int kProbAdaptShift = 4;
inline constexpr uint32_t kRangeTop = 1u << 24;

class RangeDecoder {
 public:
  RangeDecoder(const uint8_t* data, size_t size) : data_(data), size_(size) {
    // The first byte an encoder writes is always 0 (bitstream.md 5.1).
    if (next_byte() != 0) bad_start_ = true;
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next_byte();
  }

  int bit(Prob& prob, int /*unused*/ = 0) {
    const uint32_t bound = (range_ >> kProbBits) * prob.p;
    int b;
    if (code_ < bound) {
      range_ = bound;
      prob.p = static_cast<uint16_t>(prob.p + (((1u << kProbBits) - prob.p) >> kProbAdaptShift));
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      prob.p = static_cast<uint16_t>(prob.p - (prob.p >> kProbAdaptShift));
      b = 1;
    }
    normalize();
    return b;
  }

  // An equiprobable bit, no adaptation.
  int raw_bit(int /*unused*/ = 0) {
    range_ >>= 1;
    int b = 0;
    if (code_ >= range_) {
      code_ -= range_;
      b = 1;
    }
    normalize();
    return b;
  }

  // True when the payload ended before the symbols did, or did not start as an encoder's does.
  bool failed() const { return overrun_ > 0 || bad_start_; }
  size_t consumed() const { return pos_; }

 private:
  uint8_t next_byte() {
    if (pos_ < size_) return data_[pos_++];
    ++overrun_;
    return 0;
  }
  void normalize() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  size_t overrun_ = 0;
  bool bad_start_ = false;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
};

}  // namespace ibrac
