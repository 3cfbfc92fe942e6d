// ByteReader: bounds-checked little-endian reads from an untrusted buffer (the byte order of
// decoder/little_endian.h, through whose load_* it reads).
//
// Every read past the end fails without touching memory and leaves a sticky error that names the
// absolute byte offset, so a parser can read a whole header and check once.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "decoder/little_endian.h"

namespace ibrac {

class ByteReader {
 public:
  // `base_offset` is where data[0] sits in the whole stream, for error messages.
  ByteReader(std::span<const uint8_t> data, uint64_t base_offset = 0)
      : data_(data), base_(base_offset) {}

  bool ok() const { return !failed_; }
  size_t position() const { return pos_; }
  uint64_t offset() const { return base_ + pos_; }
  size_t remaining() const { return data_.size() - pos_; }
  // Offset of the first read that failed.
  uint64_t error_offset() const { return base_ + fail_pos_; }

  uint8_t u8() {
    uint8_t v = 0;
    read(&v, 1);
    return v;
  }
  uint16_t u16() {
    uint8_t b[2] = {0, 0};
    read(b, 2);
    return load_u16(b);
  }
  uint32_t u32() {
    uint8_t b[4] = {0, 0, 0, 0};
    read(b, 4);
    return load_u32(b);
  }
  // Two 32-bit reads, so that a read cut short names where its second half starts.
  uint64_t u64() {
    const uint64_t lo = u32();
    const uint64_t hi = u32();
    return lo | (hi << 32);
  }
  double f64() {
    const uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  // A view of the next n bytes, or an empty span (and the sticky error) if there are fewer.
  std::span<const uint8_t> bytes(size_t n) {
    if (failed_ || n > remaining()) {
      fail();
      return {};
    }
    auto s = data_.subspan(pos_, n);
    pos_ += n;
    return s;
  }

 private:
  void read(uint8_t* out, size_t n) {
    if (failed_ || n > remaining()) {
      fail();
      return;
    }
    std::memcpy(out, data_.data() + pos_, n);
    pos_ += n;
  }
  void fail() {
    if (!failed_) fail_pos_ = pos_;
    failed_ = true;
  }

  std::span<const uint8_t> data_;
  uint64_t base_;
  size_t pos_ = 0;
  size_t fail_pos_ = 0;
  bool failed_ = false;
};

}  // namespace ibrac
