// Helpers shared by the fuzz targets (fuzz/README.md): an exact-size copy of the input, option
// bytes taken from its end, a private temporary folder for the loaders that take a path, and the
// checks every target makes on what a parser returns.
//
// A target must never crash, hang or allocate what a header merely claims; beyond that, these
// checks turn a broken promise of the library (a multi-line error, an error that does not name
// the file) into an abort, so that libFuzzer and the corpus replay both report it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <span>
#include <string>

#include "base/status.h"

namespace ibrac::fuzz {

// Aborts with a message: a property the library promises does not hold for this input.
#define IBRAC_FUZZ_EXPECT(cond, ...)                                                        \
  do {                                                                                      \
    if (!(cond)) {                                                                          \
      std::fprintf(stderr, "%s:%d: fuzz property failed: %s\n", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, "  " __VA_ARGS__);                                               \
      std::fprintf(stderr, "\n");                                                           \
      std::abort();                                                                         \
    }                                                                                       \
  } while (0)

// The input in a heap block of exactly its size (as dav1d's fuzzer does), so that AddressSanitizer
// sees a read one byte past the end; libFuzzer's own buffer may have slack after it. Option bytes
// are taken off the end with take_last().
class Input {
 public:
  Input(const uint8_t* data, size_t size) : size_(size), bytes_(new uint8_t[size ? size : 1]) {
    if (size) std::memcpy(bytes_.get(), data, size);
  }
  std::span<const uint8_t> span() const { return {bytes_.get(), size_}; }
  const uint8_t* data() const { return bytes_.get(); }
  uint8_t* mutable_data() { return bytes_.get(); }
  size_t size() const { return size_; }
  // Removes and returns the last byte (0 when empty): libjxl's way of letting the fuzzer choose
  // how the API is driven, while the rest of the input stays the data.
  uint8_t take_last() {
    if (size_ == 0) return 0;
    return bytes_[--size_];
  }
  // An exact-size copy of what is left (after take_last()).
  Input exact() const { return Input(bytes_.get(), size_); }

 private:
  size_t size_;
  std::unique_ptr<uint8_t[]> bytes_;
};

// Writes `bytes` to a file called `name` in a folder private to this process (created on first
// use, removed at exit) and returns its path. Loaders that only take paths read it back.
std::string write_temp_file(const std::string& name, std::span<const uint8_t> bytes);

// True when IBRAC_FUZZ_DEBUG is set: every checked status is printed, to see how far an input
// gets (triage, and checking that seeds are valid).
inline bool debug_enabled() {
  static const bool on = std::getenv("IBRAC_FUZZ_DEBUG") != nullptr;
  return on;
}

// The promise of status.h and of every loader's header: an error is one non-empty line, and an
// error about a file names it first.
inline void expect_one_line(const Status& s) {
  if (debug_enabled()) std::fprintf(stderr, "  status: %s\n", s.ok() ? "ok" : s.message().c_str());
  if (s.ok()) return;
  IBRAC_FUZZ_EXPECT(!s.message().empty(), "empty error message");
  IBRAC_FUZZ_EXPECT(s.message().find('\n') == std::string::npos, "multi-line error: %s",
                    s.message().c_str());
}
inline void expect_names_file(const Status& s, const std::string& path) {
  expect_one_line(s);
  if (s.ok()) return;
  IBRAC_FUZZ_EXPECT(s.message().rfind(path, 0) == 0, "error does not start with the path %s: %s",
                    path.c_str(), s.message().c_str());
}

}  // namespace ibrac::fuzz
