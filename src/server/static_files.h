// The web client's files as the HTTP server hands them out: embedded in the binary at build time
// (web/CMakeLists.txt generates the table), or read from a --web-root folder during
// development. Either way a request can only ever name a file of the client's own folder:
// request_path_to_name() admits plain relative names made of [A-Za-z0-9._-] segments and
// nothing else (no "..", no absolute paths, no percent escapes, no NUL, no hidden files), and
// files under a web root must resolve inside it after symlinks.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "base/status.h"

namespace ibrac::server {

struct EmbeddedFile {
  std::string_view name;  // relative to the client's folder: "index.html", "app.js"
  std::span<const unsigned char> bytes;
};

// The files compiled into the binary (generated web_assets.cpp); empty when the build had none.
std::span<const EmbeddedFile> embedded_files();

// "/" -> "index.html", "/app.js?v=2" -> "app.js". not_found() for anything that is not a plain
// name of the client's folder.
StatusOr<std::string> request_path_to_name(std::string_view target);

// Whether `name` is one of the page's own files (the embedded table's names: index.html and
// its scripts, style and WebAssembly decoder), which are served without an access token.
bool is_page_file(std::string_view name);

// Content-Type by extension; application/octet-stream for unknown ones.
std::string_view content_type_for(std::string_view name);

// The bytes of a client file: from `web_root` when it is not empty, else from the embedded
// table. not_found() when there is no such file.
StatusOr<std::string> load_client_file(const std::string& web_root, const std::string& name);

}  // namespace ibrac::server
