#include "volume/volume_io_util.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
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

std::string dims_string(const int64_t dims[3]) {
  return std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]);
}

Status check_dims(const int64_t dims[3], const std::string& source) {
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) {
      return corrupt(source + " " + dims_string(dims) + " voxels (every size must be >= 1)");
    }
    if (dims[i] > 65535) {
      return limit_exceeded(source + " " + dims_string(dims) +
                            " voxels (a side may hold at most 65535)");
    }
  }
  const int64_t n = dims[0] * dims[1] * dims[2];
  if (n > kMaxVolumeVoxels) {
    return limit_exceeded(source + " " + dims_string(dims) + " = " + std::to_string(n) +
                          " voxels, more than the limit of " + std::to_string(kMaxVolumeVoxels));
  }
  return Status::Ok();
}

std::string payload_text(const int64_t dims[3], SampleType t) {
  const uint64_t bytes =
      static_cast<uint64_t>(dims[0] * dims[1] * dims[2]) * static_cast<uint64_t>(sample_size(t));
  return dims_string(dims) + " " + sample_type_name(t) + " = " + std::to_string(bytes) + " bytes";
}

namespace {

template <typename T>
std::vector<float> normalize_typed(const uint8_t* bytes, int64_t n, bool swap, FileValueMap* map) {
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
  if (map) {
    const bool any = r.first <= r.second;
    map->raw_lo = any ? r.first : 0;
    map->raw_hi = any ? r.second : 0;
    map->integer = std::numeric_limits<T>::is_integer;
  }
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

std::vector<float> normalize_samples(const uint8_t* bytes, int64_t n, SampleType t, bool swap,
                                     FileValueMap* map) {
  switch (t) {
    case SampleType::kUint8: {
      if (map) {
        map->raw_lo = 0;
        map->raw_hi = 255;
        map->integer = true;
      }
      std::vector<float> out(static_cast<size_t>(n));
      tbb::parallel_for(tbb::blocked_range<int64_t>(0, n, 1 << 16),
                        [&](const tbb::blocked_range<int64_t>& br) {
                          for (int64_t i = br.begin(); i != br.end(); ++i)
                            out[static_cast<size_t>(i)] = static_cast<float>(bytes[i]) / 255.0f;
                        });
      return out;
    }
    case SampleType::kInt8:
      return normalize_typed<int8_t>(bytes, n, swap, map);
    case SampleType::kUint16:
      return normalize_typed<uint16_t>(bytes, n, swap, map);
    case SampleType::kInt16:
      return normalize_typed<int16_t>(bytes, n, swap, map);
    case SampleType::kUint32:
      return normalize_typed<uint32_t>(bytes, n, swap, map);
    case SampleType::kInt32:
      return normalize_typed<int32_t>(bytes, n, swap, map);
    case SampleType::kFloat32:
      return normalize_typed<float>(bytes, n, swap, map);
    case SampleType::kFloat64:
      return normalize_typed<double>(bytes, n, swap, map);
  }
  return {};
}

}  // namespace ibrac::volume_internal
