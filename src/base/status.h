// Status and StatusOr<T>: the library's one way to report an error that input caused.
//
// Untrusted input (files, streams, network messages) never aborts: every parser returns a
// Status naming what was wrong and where. Programming mistakes are a different thing and are
// caught by IBRAC_CHECK (base/check.h). Exceptions do not cross library boundaries; the CLI and
// server turn a Status into a message and an exit code. Standard library only (decoder side).
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "base/check.h"

namespace ibrac {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // the caller passed something unusable (a bad option, a bad size)
  kNotFound,         // a file or named thing does not exist
  kCorrupt,          // input bytes break the format (truncated, bad checksum, bad field)
  kUnsupported,      // well formed, but a feature or version this build does not handle
  kLimit,            // input asks for more than the limits this build enforces
  kIo,               // the operating system failed a read or write
  kCancelled,        // the caller asked the work to stop before it finished (no error of input)
  kInternal,
};

// The codes' names for callers outside C++: the WebAssembly API exports them
// (web/wasm/wasm_api.cpp) so JavaScript tests a code by name, never by number or message.
inline const char* status_code_name(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid_argument";
    case StatusCode::kNotFound:
      return "not_found";
    case StatusCode::kCorrupt:
      return "corrupt";
    case StatusCode::kUnsupported:
      return "unsupported";
    case StatusCode::kLimit:
      return "limit";
    case StatusCode::kIo:
      return "io";
    case StatusCode::kCancelled:
      return "cancelled";
    case StatusCode::kInternal:
      return "internal";
  }
  return "";
}
// One past the last code.
inline constexpr int kStatusCodeCount = static_cast<int>(StatusCode::kInternal) + 1;

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Adds context in front of the message, e.g. the file name: "brain.den: header: ...".
  Status with_context(const std::string& context) const {
    if (ok()) return *this;
    return Status(code_, context + ": " + message_);
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status invalid_argument(std::string m) {
  return {StatusCode::kInvalidArgument, std::move(m)};
}
inline Status not_found(std::string m) {
  return {StatusCode::kNotFound, std::move(m)};
}
inline Status corrupt(std::string m) {
  return {StatusCode::kCorrupt, std::move(m)};
}
inline Status unsupported(std::string m) {
  return {StatusCode::kUnsupported, std::move(m)};
}
inline Status limit_exceeded(std::string m) {
  return {StatusCode::kLimit, std::move(m)};
}
inline Status io_error(std::string m) {
  return {StatusCode::kIo, std::move(m)};
}
inline Status cancelled(std::string m) {
  return {StatusCode::kCancelled, std::move(m)};
}

// A value or the error that prevented it. Reading the value of an error, and making a StatusOr
// from an ok Status (which would hold neither), are programming mistakes: IBRAC_CHECK aborts.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT
    IBRAC_CHECK(!status_.ok());
  }
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & {
    check_has_value();
    return *value_;
  }
  const T& value() const& {
    check_has_value();
    return *value_;
  }
  T&& value() && {
    check_has_value();
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }

 private:
  void check_has_value() const { IBRAC_CHECK(value_.has_value()); }

  Status status_;
  std::optional<T> value_;
};

}  // namespace ibrac

#define IBRAC_CONCAT_INNER(a, b) a##b
#define IBRAC_CONCAT(a, b) IBRAC_CONCAT_INNER(a, b)

// Returns the Status from the enclosing function if `expr` is not ok.
#define IBRAC_RETURN_IF_ERROR(expr)                \
  do {                                             \
    ::ibrac::Status ibrac_status_ = (expr);        \
    if (!ibrac_status_.ok()) return ibrac_status_; \
  } while (0)

// `IBRAC_ASSIGN_OR_RETURN(auto x, f());` declares x from a StatusOr or returns its error.
#define IBRAC_ASSIGN_OR_RETURN(lhs, expr) \
  IBRAC_ASSIGN_OR_RETURN_IMPL(IBRAC_CONCAT(ibrac_statusor_, __LINE__), lhs, expr)
#define IBRAC_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                \
  if (!tmp.ok()) return tmp.status();               \
  lhs = std::move(tmp).value()
