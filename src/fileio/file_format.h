// What a data file holds by its bytes, not its name: the magic numbers of the formats ibrac
// reads (a .nii.gz renamed to .obj is still NIfTI). Loaders choose by content first and by
// extension only where the format has no magic (OBJ, raw voxels). Reads at most a few KiB
// (inflated, for gzip), whatever the file claims.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/status.h"

namespace ibrac {

enum class FileFormat {
  kUnknown,    // no magic this file knows (OBJ, raw voxels, anything else)
  kNifti1,     // sizeof_hdr 348 and magic "n+1" / "ni1" at byte 344
  kNifti2,     // sizeof_hdr 540 and magic "n+2" / "ni2" at byte 4
  kNrrd,       // "NRRD"
  kDen,        // VolPack: version 1 in either byte order, map_len and map_length fit the size
  kPly,        // "ply" and a line end
  kStlBinary,  // 80-byte header, triangle count n, 84 + 50 n bytes in all
  kStlAscii,   // "solid ... facet"
  kGlb,        // "glTF"
  kGltf,       // a JSON object with "asset"
  kOff,        // "OFF"
};

struct SniffedFile {
  FileFormat format = FileFormat::kUnknown;
  bool gzipped = false;  // the bytes are gzip ("\x1f\x8b"); format is what they inflate to
};

// "NIfTI-1", "binary STL", ...
const char* file_format_name(FileFormat format);
// "gzip-compressed NIfTI-1", "PLY", "gzip-compressed data" (unknown inside), "unknown data".
std::string describe(const SniffedFile& file);
// True for the formats a volume loader reads, false for the mesh ones and kUnknown.
bool is_volume_format(FileFormat format);
// The usual extension of a format (".nii", ".ply", ".stl", ...; "" for kUnknown).
const char* file_format_extension(FileFormat format);

// The format of a file's first bytes. `total_size`: the whole (inflated) content's size when
// known, 0 when not (binary STL and .den are recognised by their size, so only when known).
FileFormat format_of_bytes(const std::vector<uint8_t>& head, uint64_t total_size);

// Reads the file's first bytes (inflating them if it is gzip) and names its format. Fails only
// when the file cannot be read; a damaged gzip stream is left to the loader to report.
StatusOr<SniffedFile> sniff_file(const std::string& path);

}  // namespace ibrac
