#include "server/access.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace ibrac::server {
namespace {

bool token_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '~' || c == '-';
}

}  // namespace

StatusOr<std::string> generate_token() {
  unsigned char bytes[kTokenBytes];
  std::FILE* f = std::fopen("/dev/urandom", "rb");
  if (!f) return io_error("access token: cannot open /dev/urandom");
  const size_t got = std::fread(bytes, 1, sizeof bytes, f);
  std::fclose(f);
  if (got != sizeof bytes) return io_error("access token: short read from /dev/urandom");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 15];
  }
  return token;
}

Status check_token(std::string_view token) {
  if (token.size() < kMinTokenLength || token.size() > kMaxTokenLength)
    return invalid_argument("--token: must be " + std::to_string(kMinTokenLength) + ".." +
                            std::to_string(kMaxTokenLength) + " characters, got " +
                            std::to_string(token.size()));
  for (char c : token)
    if (!token_char(c)) return invalid_argument("--token: only A-Z a-z 0-9 . _ ~ - are allowed");
  return Status::Ok();
}

bool is_loopback_address(const std::string& address) {
  in_addr v4{};
  if (inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, address.c_str(), &v6) != 1) return false;
  const unsigned char* b = v6.s6_addr;
  static constexpr unsigned char kZero[10] = {};
  if (std::memcmp(b, kZero, 10) != 0) return false;
  if (b[10] == 0 && b[11] == 0) {  // ::1
    return b[12] == 0 && b[13] == 0 && b[14] == 0 && b[15] == 1;
  }
  return b[10] == 0xff && b[11] == 0xff && b[12] == 127;  // ::ffff:127.x.y.z
}

StatusOr<std::string> required_token(const std::string& bind, const std::string& given,
                                     bool no_token) {
  if (no_token && !given.empty())
    return invalid_argument("--no-token and --token exclude each other");
  if (no_token) return std::string();
  if (!given.empty()) {
    IBRAC_RETURN_IF_ERROR(check_token(given));
    return given;
  }
  if (is_loopback_address(bind)) return std::string();
  return generate_token();
}

std::optional<std::string_view> query_value(std::string_view target, std::string_view key) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view query = target.substr(q + 1);
  query = query.substr(0, query.find('#'));
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (pair.size() > key.size() && pair.substr(0, key.size()) == key && pair[key.size()] == '=')
      return pair.substr(key.size() + 1);
  }
  return std::nullopt;
}

bool token_matches(std::string_view expected, std::string_view given) {
  // Every byte position up to the longer length is compared, whatever came before, so the
  // time says nothing about how much of a guess was right.
  const size_t n = std::max(expected.size(), given.size());
  unsigned diff = expected.size() == given.size() ? 0u : 1u;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char a = i < expected.size() ? static_cast<unsigned char>(expected[i]) : 0;
    const unsigned char b = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    diff |= static_cast<unsigned>(a ^ b);
  }
  return diff == 0;
}

Access check_access(std::string_view expected, std::string_view target) {
  if (expected.empty()) return Access::kAllowed;
  const std::optional<std::string_view> given = query_value(target, "token");
  if (!given) return Access::kNoToken;
  return token_matches(expected, *given) ? Access::kAllowed : Access::kWrongToken;
}

}  // namespace ibrac::server
