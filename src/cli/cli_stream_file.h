// Reading a whole .ibrac file for decode and info: the size is the file's, never a claim inside
// it, and the split into records is index_stream's (docs/bitstream.md section 8).
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "base/status.h"

namespace ibrac::cli {

inline constexpr uint64_t kMaxStreamFileBytes = 16ull << 30;

inline StatusOr<std::vector<uint8_t>> read_stream_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return not_found(path + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0) return io_error(path + ": cannot read its size");
  if (static_cast<uint64_t>(size) > kMaxStreamFileBytes)
    return limit_exceeded(path + ": larger than 16 GiB");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    return io_error(path + ": read failed");
  return bytes;
}

}  // namespace ibrac::cli
