#include "cli/cli_serve_urls.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <algorithm>

namespace ibrac::cli {
namespace {

// The machine's addresses a browser elsewhere can reach: up, not loopback, not IPv6
// link-local (which would need an interface name in the URL).
std::vector<std::string> interface_hosts(bool with_ipv6) {
  std::vector<std::string> v4, v6;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return {};
  for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || !(a->ifa_flags & IFF_UP) || (a->ifa_flags & IFF_LOOPBACK))
      continue;
    char text[INET6_ADDRSTRLEN] = {};
    if (a->ifa_addr->sa_family == AF_INET) {
      const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
      if (inet_ntop(AF_INET, &in->sin_addr, text, sizeof text)) v4.push_back(text);
    } else if (with_ipv6 && a->ifa_addr->sa_family == AF_INET6) {
      const auto* in = reinterpret_cast<const sockaddr_in6*>(a->ifa_addr);
      if (IN6_IS_ADDR_LINKLOCAL(&in->sin6_addr) || IN6_IS_ADDR_LOOPBACK(&in->sin6_addr)) continue;
      if (inet_ntop(AF_INET6, &in->sin6_addr, text, sizeof text))
        v6.push_back("[" + std::string(text) + "]");
    }
  }
  freeifaddrs(list);
  v4.insert(v4.end(), v6.begin(), v6.end());
  // An interface may carry one address twice (aliases); print each once, in the order found.
  std::vector<std::string> unique;
  for (const std::string& h : v4)
    if (std::find(unique.begin(), unique.end(), h) == unique.end()) unique.push_back(h);
  return unique;
}

}  // namespace

std::vector<std::string> urls_to_open(const std::string& listening_url, const std::string& suffix) {
  const std::string scheme = "http://";
  const size_t host_end = listening_url.rfind(':');
  if (listening_url.rfind(scheme, 0) != 0 || host_end == std::string::npos ||
      host_end < scheme.size())
    return {listening_url + suffix};
  const std::string host = listening_url.substr(scheme.size(), host_end - scheme.size());
  const std::string rest = listening_url.substr(host_end);  // ":PORT/"
  const bool any4 = host == "0.0.0.0", any6 = host == "[::]";
  if (!any4 && !any6) return {listening_url + suffix};
  std::vector<std::string> urls;
  for (const std::string& h : interface_hosts(any6)) urls.push_back(scheme + h + rest + suffix);
  urls.push_back(scheme + "localhost" + rest + suffix);
  return urls;
}

}  // namespace ibrac::cli
