#include "volume/volume_io_util.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>
#include <utility>

#include "volume/volume_io.h"

namespace ibrac::volume_internal {

int sample_size(SampleType t) {
  switch (t) {
    case SampleType::kUint8:
    case SampleType::kInt8:
      return 1;
    case SampleType::kUint16:
    case SampleType::kInt16:
      return 2;
    case SampleType::kUint32:
    case SampleType::kInt32:
    case SampleType::kFloat32:
      return 4;
    case SampleType::kFloat64:
      return 8;
  }
  return 1;
}

const char* sample_type_name(SampleType t) {
  switch (t) {
    case SampleType::kUint8:
      return "uint8";
    case SampleType::kInt8:
      return "int8";
    case SampleType::kUint16:
      return "uint16";
    case SampleType::kInt16:
      return "int16";
    case SampleType::kUint32:
      return "uint32";
    case SampleType::kInt32:
      return "int32";
    case SampleType::kFloat32:
      return "float32";
    case SampleType::kFloat64:
      return "float64";
  }
  return "?";
}

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (suffix.size() > s.size()) return false;
  const size_t off = s.size() - suffix.size();
  for (size_t i = 0; i < suffix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(s[off + i])) !=
        std::tolower(static_cast<unsigned char>(suffix[i])))
      return false;
  }
  return true;
}

StatusOr<uint64_t> file_size(const std::string& path) {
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
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return io_error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<uint8_t> out;
  if (offset > static_cast<uint64_t>(std::numeric_limits<long>::max()) ||
      std::fseek(f, static_cast<long>(offset), SEEK_SET) != 0) {
    std::fclose(f);
    return io_error(path + ": cannot seek to byte " + std::to_string(offset));
  }
  out.resize(n);
  const size_t got = n ? std::fread(out.data(), 1, n, f) : 0;
  std::fclose(f);
  if (got != n) {
    return io_error(path + ": read " + std::to_string(got) + " of " + std::to_string(n) + " bytes");
  }
  return out;
}

StatusOr<std::vector<uint8_t>> read_gzip_capped(const std::string& path, uint64_t max_bytes) {
  // zlib passes non-gzip files through unchanged; a .gz that is not gzip is an error here.
  IBRAC_ASSIGN_OR_RETURN(const uint64_t size, file_size(path));
  IBRAC_ASSIGN_OR_RETURN(const std::vector<uint8_t> magic,
                         read_file_range(path, 0, std::min<uint64_t>(size, 2)));
  if (magic.size() < 2 || magic[0] != 0x1f || magic[1] != 0x8b) {
    return corrupt(path + ": not a gzip file (no gzip magic)");
  }
  gzFile gz = gzopen(path.c_str(), "rb");
  if (!gz) return io_error(path + ": cannot open");
  gzbuffer(gz, 1 << 17);
  std::vector<uint8_t> out;
  const uint64_t limit = max_bytes + 1;
  constexpr size_t kChunk = size_t{1} << 20;
  while (out.size() < limit) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(kChunk, limit - out.size()));
    const size_t old = out.size();
    out.resize(old + want);  // grows only with bytes the stream really delivers
    const int got = gzread(gz, out.data() + old, static_cast<unsigned>(want));
    if (got < 0) {
      int errnum = 0;
      const char* msg = gzerror(gz, &errnum);
      std::string m = path + ": gzip stream is corrupt (" + (msg ? msg : "?") + ")";
      gzclose(gz);
      return corrupt(m);
    }
    out.resize(old + static_cast<size_t>(got));
    if (static_cast<size_t>(got) < want) {
      // Short read: end of stream, or a truncated stream that zlib reports as Z_BUF_ERROR.
      int errnum = 0;
      const char* msg = gzerror(gz, &errnum);
      if (errnum != Z_OK && errnum != Z_STREAM_END) {
        std::string m = path + ": gzip stream is truncated or corrupt (" + (msg ? msg : "?") +
                        ") after " + std::to_string(out.size()) + " bytes";
        gzclose(gz);
        return corrupt(m);
      }
      break;
    }
  }
  gzclose(gz);
  return out;
}

std::string dims_string(const int64_t dims[3]) {
  return std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]);
}

Status check_dims(const int64_t dims[3]) {
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) {
      return corrupt("header claims " + dims_string(dims) + " voxels (every size must be >= 1)");
    }
    if (dims[i] > 65535) {
      return limit_exceeded("header claims " + dims_string(dims) +
                            " voxels (a side may hold at most 65535)");
    }
  }
  const int64_t n = dims[0] * dims[1] * dims[2];
  if (n > kMaxVolumeVoxels) {
    return limit_exceeded("header claims " + dims_string(dims) + " = " + std::to_string(n) +
                          " voxels, more than the limit of " + std::to_string(kMaxVolumeVoxels));
  }
  return Status::Ok();
}

namespace {

template <typename T>
T load_sample(const uint8_t* p, bool swap) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <typename T>
std::vector<float> normalize_typed(const uint8_t* bytes, int64_t n, bool swap) {
  using Range = std::pair<double, double>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto value = [&](int64_t i) {
    const double v = static_cast<double>(load_sample<T>(bytes + i * sizeof(T), swap));
    return v;
  };
  const Range r = tbb::parallel_reduce(
      tbb::blocked_range<int64_t>(0, n, 1 << 16), Range{kInf, -kInf},
      [&](const tbb::blocked_range<int64_t>& br, Range acc) {
        for (int64_t i = br.begin(); i != br.end(); ++i) {
          const double v = value(i);
          if (!std::isfinite(v)) continue;
          acc.first = std::min(acc.first, v);
          acc.second = std::max(acc.second, v);
        }
        return acc;
      },
      [](Range a, Range b) {
        return Range{std::min(a.first, b.first), std::max(a.second, b.second)};
      });
  std::vector<float> out(static_cast<size_t>(n), 0.0f);
  if (!(r.first < r.second)) return out;  // constant (or all non-finite) data: all zero
  const double lo = r.first, inv = 1.0 / (r.second - r.first);
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, n, 1 << 16),
                    [&](const tbb::blocked_range<int64_t>& br) {
                      for (int64_t i = br.begin(); i != br.end(); ++i) {
                        const double v = value(i);
                        const double u = std::isfinite(v) ? (v - lo) * inv : 0.0;
                        out[static_cast<size_t>(i)] = static_cast<float>(std::clamp(u, 0.0, 1.0));
                      }
                    });
  return out;
}

}  // namespace

std::vector<float> normalize_samples(const uint8_t* bytes, int64_t n, SampleType t, bool swap) {
  switch (t) {
    case SampleType::kUint8: {
      std::vector<float> out(static_cast<size_t>(n));
      tbb::parallel_for(tbb::blocked_range<int64_t>(0, n, 1 << 16),
                        [&](const tbb::blocked_range<int64_t>& br) {
                          for (int64_t i = br.begin(); i != br.end(); ++i)
                            out[static_cast<size_t>(i)] = static_cast<float>(bytes[i]) / 255.0f;
                        });
      return out;
    }
    case SampleType::kInt8:
      return normalize_typed<int8_t>(bytes, n, swap);
    case SampleType::kUint16:
      return normalize_typed<uint16_t>(bytes, n, swap);
    case SampleType::kInt16:
      return normalize_typed<int16_t>(bytes, n, swap);
    case SampleType::kUint32:
      return normalize_typed<uint32_t>(bytes, n, swap);
    case SampleType::kInt32:
      return normalize_typed<int32_t>(bytes, n, swap);
    case SampleType::kFloat32:
      return normalize_typed<float>(bytes, n, swap);
    case SampleType::kFloat64:
      return normalize_typed<double>(bytes, n, swap);
  }
  return {};
}

}  // namespace ibrac::volume_internal
