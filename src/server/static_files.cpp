#include "server/static_files.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

namespace ibrac::server {
namespace {

constexpr size_t kMaxNameLength = 200;
constexpr uintmax_t kMaxFileBytes = 64u << 20;

bool name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '-';
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

}  // namespace

StatusOr<std::string> request_path_to_name(std::string_view target) {
  const size_t query = target.find_first_of("?#");
  std::string_view path = target.substr(0, query);
  if (path.empty() || path[0] != '/') return not_found("request path must start with '/'");
  path.remove_prefix(1);
  if (path.empty()) return std::string("index.html");
  if (path.size() > kMaxNameLength) return not_found("request path is too long");
  // Segments between '/' must be non-empty names that do not start with '.', which rules out
  // "." and ".." and hidden files; every other byte (%, \, NUL, ':') is refused outright.
  size_t start = 0;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i < path.size() && path[i] != '/') {
      if (!name_char(path[i]))
        return not_found("request path has a character outside [A-Za-z0-9._-/]");
      continue;
    }
    if (i == start) return not_found("request path has an empty segment");
    if (path[start] == '.') return not_found("request path has a segment starting with '.'");
    start = i + 1;
  }
  return std::string(path);
}

bool is_page_file(std::string_view name) {
  for (const EmbeddedFile& f : embedded_files())
    if (f.name == name) return true;
  return false;
}

std::string_view content_type_for(std::string_view name) {
  if (ends_with(name, ".html")) return "text/html; charset=utf-8";
  if (ends_with(name, ".js")) return "text/javascript; charset=utf-8";
  if (ends_with(name, ".css")) return "text/css; charset=utf-8";
  if (ends_with(name, ".wasm")) return "application/wasm";
  if (ends_with(name, ".json")) return "application/json";
  if (ends_with(name, ".svg")) return "image/svg+xml";
  if (ends_with(name, ".png")) return "image/png";
  if (ends_with(name, ".ico")) return "image/x-icon";
  return "application/octet-stream";
}

StatusOr<std::string> load_client_file(const std::string& web_root, const std::string& name) {
  if (web_root.empty()) {
    for (const EmbeddedFile& f : embedded_files()) {
      if (f.name == name) return std::string(f.bytes.begin(), f.bytes.end());
    }
    return not_found(name + ": no such file");
  }
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path root = fs::canonical(web_root, ec);
  if (ec) return not_found(web_root + ": " + ec.message());
  const fs::path file = fs::canonical(root / name, ec);
  if (ec) return not_found(name + ": no such file");
  // A symlink inside the root must not lead out of it.
  const fs::path rel = file.lexically_relative(root);
  if (rel.empty() || *rel.begin() == "..") return not_found(name + ": outside the web root");
  if (!fs::is_regular_file(file, ec)) return not_found(name + ": not a file");
  const uintmax_t size = fs::file_size(file, ec);
  if (ec || size > kMaxFileBytes) return not_found(name + ": unreadable or too large");
  std::ifstream in(file, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) return io_error(name + ": read failed");
  return bytes;
}

}  // namespace ibrac::server
