#include "fileio/file_format.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <string_view>

#include "fileio/file_reader.h"

namespace ibrac {
namespace {

// Enough for every magic here, and for ASCII STL's first "facet" after a long solid name.
constexpr uint64_t kSniffBytes = 4096;
constexpr uint64_t kDenHeaderBytes = 62;

uint32_t u32(const std::vector<uint8_t>& b, size_t at, bool big) {
  const uint8_t* p = b.data() + at;
  return big ? (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3]
             : (uint32_t{p[3]} << 24) | (uint32_t{p[2]} << 16) | (uint32_t{p[1]} << 8) | p[0];
}
uint16_t u16(const std::vector<uint8_t>& b, size_t at, bool big) {
  const uint8_t* p = b.data() + at;
  return big ? static_cast<uint16_t>((p[0] << 8) | p[1])
             : static_cast<uint16_t>((p[1] << 8) | p[0]);
}

bool starts_with(const std::vector<uint8_t>& b, std::string_view s, size_t at = 0) {
  return b.size() >= at + s.size() && std::memcmp(b.data() + at, s.data(), s.size()) == 0;
}

bool nifti(const std::vector<uint8_t>& b, uint32_t header_size, size_t magic_at, char version) {
  if (b.size() < magic_at + 4) return false;
  if (u32(b, 0, false) != header_size && u32(b, 0, true) != header_size) return false;
  const char plus[4] = {'n', '+', version, '\0'}, pair[4] = {'n', 'i', version, '\0'};
  return std::memcmp(b.data() + magic_at, plus, 4) == 0 ||
         std::memcmp(b.data() + magic_at, pair, 4) == 0;
}

bool den(const std::vector<uint8_t>& b, uint64_t size) {
  if (size < kDenHeaderBytes || b.size() < kDenHeaderBytes) return false;
  for (const bool big : {false, true}) {
    if (u16(b, 0, big) != 1) continue;
    uint64_t n = 1;
    for (int i = 0; i < 3; ++i) n *= u16(b, 2 + 2 * (24 + i), big);  // map_len
    if (n > 0 && n == u32(b, 58, big) && n == size - kDenHeaderBytes) return true;
  }
  return false;
}

std::string_view text_of(const std::vector<uint8_t>& b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

}  // namespace

const char* file_format_name(FileFormat format) {
  switch (format) {
    case FileFormat::kNifti1:
      return "NIfTI-1";
    case FileFormat::kNifti2:
      return "NIfTI-2";
    case FileFormat::kNrrd:
      return "NRRD";
    case FileFormat::kDen:
      return "VolPack .den";
    case FileFormat::kPly:
      return "PLY";
    case FileFormat::kStlBinary:
      return "binary STL";
    case FileFormat::kStlAscii:
      return "ASCII STL";
    case FileFormat::kGlb:
      return "glTF binary (GLB)";
    case FileFormat::kGltf:
      return "glTF";
    case FileFormat::kOff:
      return "OFF";
    case FileFormat::kUnknown:
      break;
  }
  return "unknown data";
}

const char* file_format_extension(FileFormat format) {
  switch (format) {
    case FileFormat::kNifti1:
    case FileFormat::kNifti2:
      return ".nii";
    case FileFormat::kNrrd:
      return ".nrrd";
    case FileFormat::kDen:
      return ".den";
    case FileFormat::kPly:
      return ".ply";
    case FileFormat::kStlBinary:
    case FileFormat::kStlAscii:
      return ".stl";
    case FileFormat::kGlb:
      return ".glb";
    case FileFormat::kGltf:
      return ".gltf";
    case FileFormat::kOff:
      return ".off";
    case FileFormat::kUnknown:
      break;
  }
  return "";
}

std::string describe(const SniffedFile& file) {
  if (file.format == FileFormat::kUnknown)
    return file.gzipped ? "gzip-compressed data" : "unknown data";
  return std::string(file.gzipped ? "gzip-compressed " : "") + file_format_name(file.format);
}

bool is_volume_format(FileFormat format) {
  return format == FileFormat::kNifti1 || format == FileFormat::kNifti2 ||
         format == FileFormat::kNrrd || format == FileFormat::kDen;
}

FileFormat format_of_bytes(const std::vector<uint8_t>& b, uint64_t total_size) {
  if (nifti(b, 348, 344, '1')) return FileFormat::kNifti1;
  if (nifti(b, 540, 4, '2')) return FileFormat::kNifti2;
  if (starts_with(b, "NRRD")) return FileFormat::kNrrd;
  if (starts_with(b, "ply\n") || starts_with(b, "ply\r")) return FileFormat::kPly;
  if (starts_with(b, "glTF")) return FileFormat::kGlb;
  if (starts_with(b, "OFF") && b.size() > 3 && std::isspace(b[3])) return FileFormat::kOff;
  // Binary STL headers may begin with "solid" too: the size decides first.
  if (total_size >= 84 && b.size() >= 84 && total_size == 84 + 50 * uint64_t{u32(b, 80, false)})
    return FileFormat::kStlBinary;
  if (den(b, total_size)) return FileFormat::kDen;
  const std::string_view text = text_of(b);
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos) {
    if (text.substr(first, 5) == "solid" && text.find("facet") != std::string_view::npos)
      return FileFormat::kStlAscii;
    if (text[first] == '{' && text.find("\"asset\"") != std::string_view::npos)
      return FileFormat::kGltf;
  }
  return FileFormat::kUnknown;
}

StatusOr<SniffedFile> sniff_file(const std::string& path) {
  IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> head,
                         read_file_range(path, 0, std::min(size, kSniffBytes)));
  SniffedFile out;
  uint64_t content_size = size;
  if (head.size() >= 2 && head[0] == 0x1f && head[1] == 0x8b) {
    out.gzipped = true;
    StatusOr<std::vector<uint8_t>> inflated = read_gzip_prefix(path, kSniffBytes);
    if (!inflated.ok()) return out;
    head = std::move(*inflated);
    // The inflated size is known only when the whole stream fit the prefix.
    content_size = head.size() <= kSniffBytes ? head.size() : 0;
  }
  out.format = format_of_bytes(head, content_size);
  return out;
}

}  // namespace ibrac
