// NRRD volumes (.nrrd with attached data, .nhdr with one detached data file). The loader reads
// the header text itself first to learn what the payload must hold and checks that against the
// bytes on disk; only then does teem parse and decode it (raw, gzip, ascii, hex encodings).
#include <teem/nrrd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>

#include "base/text.h"
#include "fileio/file_reader.h"
#include "volume/volume_io.h"
#include "volume/volume_io_util.h"

namespace ibrac {

using volume_internal::SampleType;

namespace {

constexpr uint64_t kMaxHeaderBytes = 1 << 20;
// deflate cannot expand data more than about 1032:1; a claim beyond that is a lie.
constexpr uint64_t kMaxGzipRatio = 1100;

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

bool parse_type(const std::string& name, SampleType* t) {
  static const std::map<std::string, SampleType> kTypes = {
      {"signed char", SampleType::kInt8},
      {"int8", SampleType::kInt8},
      {"int8_t", SampleType::kInt8},
      {"uchar", SampleType::kUint8},
      {"unsigned char", SampleType::kUint8},
      {"uint8", SampleType::kUint8},
      {"uint8_t", SampleType::kUint8},
      {"short", SampleType::kInt16},
      {"short int", SampleType::kInt16},
      {"signed short", SampleType::kInt16},
      {"signed short int", SampleType::kInt16},
      {"int16", SampleType::kInt16},
      {"int16_t", SampleType::kInt16},
      {"ushort", SampleType::kUint16},
      {"unsigned short", SampleType::kUint16},
      {"unsigned short int", SampleType::kUint16},
      {"uint16", SampleType::kUint16},
      {"uint16_t", SampleType::kUint16},
      {"int", SampleType::kInt32},
      {"signed int", SampleType::kInt32},
      {"int32", SampleType::kInt32},
      {"int32_t", SampleType::kInt32},
      {"uint", SampleType::kUint32},
      {"unsigned int", SampleType::kUint32},
      {"uint32", SampleType::kUint32},
      {"uint32_t", SampleType::kUint32},
      {"float", SampleType::kFloat32},
      {"double", SampleType::kFloat64},
  };
  const auto it = kTypes.find(ascii_lower(name));
  if (it == kTypes.end()) return false;
  *t = it->second;
  return true;
}

struct NrrdClaim {
  int64_t dims[3] = {0, 0, 0};
  SampleType type = SampleType::kUint8;
  std::string encoding = "raw";
  std::string data_file;  // resolved path of the payload
  uint64_t payload_offset = 0;
  uint64_t payload_bytes = 0;
  bool skips = false;  // "line skip" or "byte skip" given: the payload start is not known here
};

// Reads the header's dimension, sizes, type, encoding and data file, and measures the payload.
StatusOr<NrrdClaim> read_claim(const std::string& path, uint64_t size) {
  IBRAC_ASSIGN_OR_RETURN(const std::vector<uint8_t> text,
                         read_file_range(path, 0, std::min(size, kMaxHeaderBytes)));
  const std::string s(text.begin(), text.end());
  // The first line must be exactly one of the magics teem knows (NRRD0001..NRRD0006): on any
  // other line teem does not fail but reads the file as another format (plain text numbers),
  // which these checks have not vetted and whose error paths leak.
  std::string magic = s.substr(0, s.find('\n'));
  if (!magic.empty() && magic.back() == '\r') magic.pop_back();
  if (magic.size() != 8 || magic.rfind("NRRD000", 0) != 0 || magic[7] < '1' || magic[7] > '6')
    return corrupt("not a NRRD file (no NRRD000x magic)");
  std::map<std::string, std::string> fields;
  size_t pos = s.find('\n');
  if (pos == std::string::npos) return corrupt("header has no line end");
  ++pos;
  bool ended = false;
  while (pos < s.size()) {
    size_t eol = s.find('\n', pos);
    if (eol == std::string::npos) eol = s.size();
    const std::string line = trim(s.substr(pos, eol - pos));
    pos = eol + 1;
    if (line.empty()) {
      ended = true;
      break;
    }
    if (line[0] == '#') continue;
    const size_t colon = line.find(": ");
    if (colon == std::string::npos) continue;  // key:=value pairs and unknown lines
    fields[ascii_lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 2));
  }
  auto field = [&](const char* a, const char* b = nullptr) -> std::string {
    auto it = fields.find(a);
    if (it == fields.end() && b) it = fields.find(b);
    return it == fields.end() ? std::string() : it->second;
  };
  NrrdClaim c;
  const std::string dimension = field("dimension");
  if (dimension.empty()) return corrupt("header has no \"dimension\" field");
  if (dimension != "3") return unsupported("dimension is " + dimension + " (only 3-D volumes)");
  {
    std::istringstream in(field("sizes"));
    for (int i = 0; i < 3; ++i) {
      if (!(in >> c.dims[i])) return corrupt("\"sizes\" does not hold three sizes");
    }
  }
  IBRAC_RETURN_IF_ERROR(volume_internal::check_dims(c.dims));
  const std::string type = field("type");
  if (type.empty()) return corrupt("header has no \"type\" field");
  if (!parse_type(type, &c.type)) return unsupported("sample type \"" + type + "\"");
  c.encoding = ascii_lower(field("encoding"));
  if (c.encoding.empty()) return corrupt("header has no \"encoding\" field");
  if (c.encoding == "gz") c.encoding = "gzip";
  if (c.encoding == "text" || c.encoding == "txt") c.encoding = "ascii";
  if (c.encoding != "raw" && c.encoding != "gzip" && c.encoding != "ascii" && c.encoding != "hex") {
    return unsupported("encoding \"" + c.encoding + "\" (raw, gzip, ascii and hex are read)");
  }
  const std::string data_file = field("data file", "datafile");
  if (data_file.empty()) {
    if (!ended) return corrupt("header does not end with an empty line before the data");
    c.data_file = path;
    c.payload_offset = std::min<uint64_t>(size, pos);
    c.payload_bytes = size - c.payload_offset;
  } else {
    if (data_file.find(' ') != std::string::npos || data_file == "LIST") {
      return unsupported("data split over several files");
    }
    std::filesystem::path p(data_file);
    if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
    c.data_file = p.string();
    StatusOr<uint64_t> dsize = regular_file_size(c.data_file);
    if (!dsize.ok()) return Status(dsize.status().code(), "data " + dsize.status().message());
    c.payload_bytes = *dsize;
  }
  c.skips = !field("line skip", "lineskip").empty() || !field("byte skip", "byteskip").empty();
  return c;
}

std::mutex& teem_mutex() {
  static std::mutex m;
  return m;
}

int signed_ras_from_direction(int space, const double* v) {
  double ras[3] = {v[0], v[1], v[2]};
  switch (space) {
    case nrrdSpaceRightAnteriorSuperior:
    case nrrdSpaceRightAnteriorSuperiorTime:
      break;
    case nrrdSpaceLeftAnteriorSuperior:
    case nrrdSpaceLeftAnteriorSuperiorTime:
      ras[0] = -ras[0];
      break;
    case nrrdSpaceLeftPosteriorSuperior:
    case nrrdSpaceLeftPosteriorSuperiorTime:
      ras[0] = -ras[0];
      ras[1] = -ras[1];
      break;
    default:
      return 0;
  }
  int best = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::fabs(ras[i]) > std::fabs(ras[best])) best = i;
  }
  if (!(std::fabs(ras[best]) > 0)) return 0;
  return ras[best] > 0 ? best + 1 : -(best + 1);
}

// The header's space directions (one column per axis) and space origin, when it has a 3-D
// space and every number is finite; else the spacing alone, as for formats without a space.
IndexToPhysical physical_of(const Nrrd& nrrd, const Vec3& spacing) {
  IndexToPhysical t = IndexToPhysical::diagonal(spacing);
  if (nrrd.spaceDim != 3) return t;
  IndexToPhysical s;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s.m[r][c] = nrrd.axis[c].spaceDirection[r];
    s.m[r][3] = std::isfinite(nrrd.spaceOrigin[r]) ? nrrd.spaceOrigin[r] : 0.0;
  }
  for (const auto& row : s.m)
    for (const double v : row)
      if (!std::isfinite(v)) return t;
  switch (nrrd.space) {
    case nrrdSpaceRightAnteriorSuperior:
    case nrrdSpaceRightAnteriorSuperiorTime:
      s.space = "RAS";
      break;
    case nrrdSpaceLeftAnteriorSuperior:
    case nrrdSpaceLeftAnteriorSuperiorTime:
      s.space = "LAS";
      break;
    case nrrdSpaceLeftPosteriorSuperior:
    case nrrdSpaceLeftPosteriorSuperiorTime:
      s.space = "LPS";
      break;
    case nrrdSpaceUnknown:
      s.space = "unnamed";  // "space dimension: 3" without a space name
      break;
    default:
      s.space = airEnumStr(nrrdSpace, nrrd.space);
  }
  return s;
}

}  // namespace

StatusOr<VolumeData> load_nrrd(const std::string& path) {
  IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
  StatusOr<NrrdClaim> claim_or = read_claim(path, size);
  if (!claim_or.ok()) return claim_or.status().with_context(path);
  const NrrdClaim& c = *claim_or;
  const int64_t n = c.dims[0] * c.dims[1] * c.dims[2];
  const uint64_t need = static_cast<uint64_t>(n) * volume_internal::sample_size(c.type);
  const std::string claim = "header claims " + volume_internal::payload_text(c.dims, c.type);
  const std::string holds = "the data holds " + std::to_string(c.payload_bytes) + " bytes";
  if (c.encoding == "raw" && c.payload_bytes < need) {
    return corrupt(path + ": " + claim + " but " + holds);
  }
  if (c.encoding == "gzip" && need / kMaxGzipRatio > c.payload_bytes) {
    return corrupt(path + ": " + claim + " but " + holds +
                   " of gzip, which cannot expand that far");
  }
  if (c.encoding == "gzip" && !c.skips) {
    // zlib would pass a payload that is not gzip through as if it were raw.
    IBRAC_ASSIGN_OR_RETURN(
        const std::vector<uint8_t> magic,
        read_file_range(c.data_file, c.payload_offset, std::min<uint64_t>(c.payload_bytes, 2)));
    if (magic.size() < 2 || magic[0] != 0x1f || magic[1] != 0x8b) {
      return corrupt(path + ": encoding is gzip but the data is not gzip (no gzip magic)");
    }
  }
  if (c.encoding == "ascii" && static_cast<uint64_t>(n) > c.payload_bytes) {
    return corrupt(path + ": " + claim + " but " + holds + " of text");
  }
  if (c.encoding == "hex" && 2 * need > c.payload_bytes) {
    return corrupt(path + ": " + claim + " but " + holds + " of hex");
  }

  std::lock_guard<std::mutex> lock(teem_mutex());
  nrrdStateVerboseIO = 0;
  Nrrd* nrrd = nrrdNew();
  if (nrrdLoad(nrrd, path.c_str(), nullptr) != 0) {
    char* err = biffGetDone(NRRD);
    std::string msg = err ? err : "unknown error";
    std::free(err);
    nrrdNuke(nrrd);
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    return corrupt(path + ": teem could not read it: " + trim(msg));
  }
  VolumeData out;
  bool same = nrrd->dim == 3 && nrrd->data != nullptr;
  for (int i = 0; same && i < 3; ++i) same = nrrd->axis[i].size == static_cast<size_t>(c.dims[i]);
  SampleType teem_type = c.type;
  switch (nrrd->type) {
    case nrrdTypeChar:
      teem_type = SampleType::kInt8;
      break;
    case nrrdTypeUChar:
      teem_type = SampleType::kUint8;
      break;
    case nrrdTypeShort:
      teem_type = SampleType::kInt16;
      break;
    case nrrdTypeUShort:
      teem_type = SampleType::kUint16;
      break;
    case nrrdTypeInt:
      teem_type = SampleType::kInt32;
      break;
    case nrrdTypeUInt:
      teem_type = SampleType::kUint32;
      break;
    case nrrdTypeFloat:
      teem_type = SampleType::kFloat32;
      break;
    case nrrdTypeDouble:
      teem_type = SampleType::kFloat64;
      break;
    default:
      same = false;
  }
  if (!same || teem_type != c.type) {
    nrrdNuke(nrrd);
    return corrupt(path + ": teem read the header differently (sizes or type)");
  }
  int ras[3] = {0, 0, 0};
  double spacing[3] = {1, 1, 1};
  const bool has_space = nrrd->spaceDim == 3;
  for (int i = 0; i < 3; ++i) {
    const NrrdAxisInfo& ax = nrrd->axis[i];
    double sp = ax.spacing;
    if (has_space && std::isfinite(ax.spaceDirection[0])) {
      sp = std::sqrt(ax.spaceDirection[0] * ax.spaceDirection[0] +
                     ax.spaceDirection[1] * ax.spaceDirection[1] +
                     ax.spaceDirection[2] * ax.spaceDirection[2]);
      ras[i] = signed_ras_from_direction(nrrd->space, ax.spaceDirection);
    }
    sp = std::fabs(sp);
    spacing[i] = (std::isfinite(sp) && sp > 1e-6 && sp < 1e6) ? sp : 1.0;
  }
  for (int i = 0; i < 3; ++i) out.grid.dims[i] = static_cast<int>(c.dims[i]);
  out.grid.spacing = Vec3(spacing[0], spacing[1], spacing[2]);
  out.physical = physical_of(*nrrd, out.grid.spacing);
  // teem has already converted the samples to this machine's byte order.
  out.grid.values = volume_internal::normalize_samples(static_cast<const uint8_t*>(nrrd->data), n,
                                                       c.type, false, &out.file_values);
  nrrdNuke(nrrd);
  if (ras[0] != 0 && ras[1] != 0 && ras[2] != 0) out.orientation = orientation_from_ras(ras);
  out.format = "nrrd";
  out.sample_type = volume_internal::sample_type_name(c.type);
  return out;
}

}  // namespace ibrac
