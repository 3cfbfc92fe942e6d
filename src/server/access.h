// Access control of `ibrac serve` (docs/security.md): a server bound to anything but loopback
// needs an access token, which the page carries from its URL (`/?token=T`) to the WebSocket
// request (`/ws?token=T`). Without the right token the WebSocket is refused and only the
// page's own files are served, so no frame, scene list or other file reaches a stranger.
// Plain C++ (no Beast), unit-tested in server_test.cpp.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "base/status.h"

namespace ibrac::server {

// Bytes of randomness in a generated token (128 bits, printed as 32 hex digits).
inline constexpr size_t kTokenBytes = 16;
// A --token must be at least this long (and made of URL-safe characters).
inline constexpr size_t kMinTokenLength = 16;
inline constexpr size_t kMaxTokenLength = 256;

// A fresh token from the operating system's CSPRNG (/dev/urandom), as lowercase hex.
StatusOr<std::string> generate_token();

// --token's value: kMinTokenLength..kMaxTokenLength characters of [A-Za-z0-9._~-], which
// travel in a URL query unescaped.
Status check_token(std::string_view token);

// The token the server requires, from --bind, --token and --no-token; empty: none. Loopback
// addresses (127.0.0.0/8, ::1) need none unless --token gives one; any other address gets
// --token's or a generated one, unless --no-token. `bind` must be a valid IP address.
StatusOr<std::string> required_token(const std::string& bind, const std::string& given,
                                     bool no_token);

// true for 127.0.0.0/8 and ::1 (and a v4-mapped loopback); false otherwise or when unparsable.
bool is_loopback_address(const std::string& address);

// The value of `key` in the query of a request target ("/ws?decoders=av1&token=ab" ->
// "ab"), the first one if repeated; nullopt when absent. Values are taken as they are (a
// token has no characters that need escaping).
std::optional<std::string_view> query_value(std::string_view target, std::string_view key);

// Whether `given` equals `expected`, in time that depends only on their lengths' maximum,
// never on where they first differ.
bool token_matches(std::string_view expected, std::string_view given);

// What a request may see (expected empty: no token is required, everything is allowed).
enum class Access { kAllowed, kNoToken, kWrongToken };
Access check_access(std::string_view expected, std::string_view target);

}  // namespace ibrac::server
