// The addresses `ibrac serve` prints for a browser to open. A server bound to a wildcard
// address (0.0.0.0, ::) listens on every interface, but "http://0.0.0.0:8080/" is not an
// address anyone can open: it gets the machine's own addresses instead.
#pragma once

#include <string>
#include <vector>

namespace ibrac::cli {

// The URLs to open for the server's listening URL ("http://HOST:PORT/"), each followed by
// `suffix` (e.g. "?token=..." or ""). A wildcard host gives the machine's non-loopback
// addresses (getifaddrs: IPv4, and for "::" also global IPv6), then localhost; any other
// host gives the URL itself.
std::vector<std::string> urls_to_open(const std::string& listening_url, const std::string& suffix);

}  // namespace ibrac::cli
