#include "fileio/file_reader.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>

#include "base/check.h"

namespace ibrac {
namespace {

// std::FILE that closes itself on every return path.
class OpenFile {
 public:
  explicit OpenFile(const std::string& path) : f_(std::fopen(path.c_str(), "rb")) {}
  ~OpenFile() {
    if (f_) std::fclose(f_);
  }
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  std::FILE* get() const { return f_; }

 private:
  std::FILE* f_;
};

Status cannot_open(const std::string& path) {
  return io_error(path + ": cannot open (" + std::strerror(errno) + ")");
}

// zlib's inflate state, ended on every return path.
class Inflater {
 public:
  Inflater() { ok_ = inflateInit2(&zs_, 15 + 16) == Z_OK; }  // gzip wrapper only
  ~Inflater() {
    if (ok_) inflateEnd(&zs_);
  }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
  bool ok() const { return ok_; }
  z_stream* operator->() { return &zs_; }
  z_stream* get() { return &zs_; }

 private:
  z_stream zs_{};
  bool ok_ = false;
};

std::string zlib_reason(const z_stream& zs) {
  return zs.msg ? zs.msg : "inflate failed";
}

// Inflates the gzip file into at most `limit` bytes; *more is set when the stream holds more
// than that (the output then has exactly `limit` bytes).
StatusOr<std::vector<uint8_t>> inflate_up_to(const std::string& path, uint64_t limit, bool* more) {
  *more = false;
  IBRAC_ASSIGN_OR_RETURN(const uint64_t file_size, regular_file_size(path));
  OpenFile file(path);
  if (!file.get()) return cannot_open(path);
  // Input chunks of 128 KiB, or the file's size if smaller: a small file (a header, a fuzz
  // input) does not pay for zeroing a buffer it never fills.
  constexpr size_t kInputChunk = size_t{1} << 17;
  std::vector<uint8_t> in(static_cast<size_t>(std::clamp<uint64_t>(file_size, 16, kInputChunk)));
  bool eof = false;
  Inflater zs;
  if (!zs.ok()) return io_error(path + ": zlib could not start");
  // Tops up the input so that it holds at least `want` bytes unless the file ends first.
  auto fill = [&](size_t want) -> Status {
    if (zs->avail_in >= want || eof) return Status::Ok();
    std::memmove(in.data(), zs->next_in, zs->avail_in);
    while (zs->avail_in < want && !eof) {
      const size_t got =
          std::fread(in.data() + zs->avail_in, 1, in.size() - zs->avail_in, file.get());
      if (got == 0) {
        if (std::ferror(file.get())) return io_error(path + ": read failed");
        eof = true;
      }
      zs->avail_in += static_cast<uInt>(got);
    }
    zs->next_in = in.data();
    return Status::Ok();
  };
  zs->next_in = in.data();
  zs->avail_in = 0;
  IBRAC_RETURN_IF_ERROR(fill(2));
  if (zs->avail_in < 2 || zs->next_in[0] != 0x1f || zs->next_in[1] != 0x8b)
    return corrupt(path + ": not a gzip file (no gzip magic)");

  std::vector<uint8_t> out;
  uint64_t produced = 0;
  for (;;) {
    // The output grows only with bytes the stream has really delivered. Once it holds `limit`
    // bytes, a one-byte probe tells whether the stream ends there.
    if (produced == out.size() && out.size() < limit)
      out.resize(static_cast<size_t>(
          std::min<uint64_t>(limit, std::max<uint64_t>(2 * out.size(), uint64_t{1} << 20))));
    const bool full = produced == out.size();
    uint8_t probe;
    const size_t room = full ? 1 : std::min<uint64_t>(out.size() - produced, UINT_MAX);
    zs->next_out = full ? &probe : out.data() + produced;
    zs->avail_out = static_cast<uInt>(room);
    IBRAC_RETURN_IF_ERROR(fill(1));
    const int r = inflate(zs.get(), Z_NO_FLUSH);
    if (full && zs->avail_out == 0) {
      *more = true;
      return out;
    }
    if (!full) produced += room - zs->avail_out;
    if (r == Z_OK) continue;
    if (r == Z_BUF_ERROR && zs->avail_in == 0 && eof)
      return corrupt(path + ": gzip stream is truncated after " + std::to_string(produced) +
                     " bytes");
    if (r != Z_STREAM_END)
      return corrupt(path + ": gzip stream is corrupt (" + zlib_reason(*zs.get()) + ")");
    // End of a member. Another one continues the data, as gzip -d reads it; anything else
    // after the last member is ignored.
    IBRAC_RETURN_IF_ERROR(fill(2));
    if (zs->avail_in >= 2 && zs->next_in[0] == 0x1f && zs->next_in[1] == 0x8b) {
      inflateReset(zs.get());
      continue;
    }
    out.resize(static_cast<size_t>(produced));
    return out;
  }
}

}  // namespace

std::string byte_count_text(uint64_t bytes) {
  if (bytes >= (uint64_t{1} << 30) && bytes % (uint64_t{1} << 30) == 0)
    return std::to_string(bytes >> 30) + " GiB";
  if (bytes >= (uint64_t{1} << 20) && bytes % (uint64_t{1} << 20) == 0)
    return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

StatusOr<uint64_t> regular_file_size(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) return not_found(path + ": no such file");
  if (!std::filesystem::is_regular_file(st)) return io_error(path + ": not a regular file");
  const uint64_t n = std::filesystem::file_size(path, ec);
  if (ec) return io_error(path + ": cannot read its size (" + ec.message() + ")");
  return n;
}

StatusOr<std::vector<uint8_t>> read_file_range(const std::string& path, uint64_t offset,
                                               uint64_t n) {
  if (n > kMaxFileReadBytes)
    return limit_exceeded(path + ": a read of " + std::to_string(n) + " bytes, more than the " +
                          "limit of " + byte_count_text(kMaxFileReadBytes));
  OpenFile file(path);
  if (!file.get()) return cannot_open(path);
  if (offset > static_cast<uint64_t>(std::numeric_limits<long>::max()) ||
      std::fseek(file.get(), static_cast<long>(offset), SEEK_SET) != 0)
    return io_error(path + ": cannot seek to byte " + std::to_string(offset));
  std::vector<uint8_t> out(static_cast<size_t>(n));
  const size_t got = n ? std::fread(out.data(), 1, out.size(), file.get()) : 0;
  if (got != n)
    return io_error(path + ": read " + std::to_string(got) + " of " + std::to_string(n) + " bytes");
  return out;
}

StatusOr<std::vector<uint8_t>> read_file(const std::string& path, uint64_t max_bytes) {
  max_bytes = std::min(max_bytes, kMaxFileReadBytes);
  IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
  if (size > max_bytes)
    return limit_exceeded(path + ": the file holds " + std::to_string(size) +
                          " bytes, more than the limit of " + byte_count_text(max_bytes));
  return read_file_range(path, 0, size);
}

StatusOr<std::vector<uint8_t>> read_gzip_file(const std::string& path, uint64_t max_bytes) {
  max_bytes = std::min(max_bytes, kMaxFileReadBytes);
  bool more = false;
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> out, inflate_up_to(path, max_bytes, &more));
  if (more) return limit_exceeded(path + ": inflates to more than " + byte_count_text(max_bytes));
  return out;
}

StatusOr<std::vector<uint8_t>> read_gzip_prefix(const std::string& path, uint64_t max_bytes) {
  max_bytes = std::min(max_bytes, kMaxFileReadBytes);
  bool more = false;
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> out, inflate_up_to(path, max_bytes + 1, &more));
  return out;
}

std::vector<uint8_t> gzip_bytes(const uint8_t* data, size_t size) {
  z_stream zs{};
  IBRAC_CHECK(deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  IBRAC_CHECK(size <= UINT_MAX);
  std::vector<uint8_t> out(deflateBound(&zs, static_cast<uLong>(size)) + 32);
  zs.next_in = const_cast<Bytef*>(data);
  zs.avail_in = static_cast<uInt>(size);
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  IBRAC_CHECK(deflate(&zs, Z_FINISH) == Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

}  // namespace ibrac
