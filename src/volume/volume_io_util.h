// Internal helpers of the volume loaders (volume_io*.cpp): bounded file reads, gzip with a
// size cap, dimension checks and sample normalization. Not part of the public API.
//
// The rule these helpers enforce: nothing is allocated for a header's claim until the claim
// has been checked against the real size of the file (or, for gzip, while decompressing,
// growing only as the stream really delivers bytes).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/status.h"
#include "volume/volume_scene.h"

namespace ibrac::volume_internal {

enum class SampleType { kUint8, kInt8, kUint16, kInt16, kUint32, kInt32, kFloat32, kFloat64 };

int sample_size(SampleType t);
const char* sample_type_name(SampleType t);

bool ends_with_ci(const std::string& s, const std::string& suffix);

// Size of a regular file; not_found when missing, io_error when not a readable file.
StatusOr<uint64_t> file_size(const std::string& path);

// Reads bytes [offset, offset + n) of a file whose size the caller has checked.
StatusOr<std::vector<uint8_t>> read_file_range(const std::string& path, uint64_t offset,
                                               uint64_t n);

// Decompresses a gzip file, stopping after max_bytes + 1 bytes so that a caller learns that
// the stream holds more than it expected without decompressing all of it.
StatusOr<std::vector<uint8_t>> read_gzip_capped(const std::string& path, uint64_t max_bytes);

// dims each in [1, 65535] and the product at most kMaxVolumeVoxels; the message names what
// the header said, e.g. "header claims 0x128x84 voxels".
Status check_dims(const int64_t dims[3]);

std::string dims_string(const int64_t dims[3]);

// Converts n samples of type t (byte-swapped when swap) to [0, 1]: 8-bit unsigned data by
// /255, other types by the data's min..max (NaN and inf count as the minimum). Uses all cores.
std::vector<float> normalize_samples(const uint8_t* bytes, int64_t n, SampleType t, bool swap);

}  // namespace ibrac::volume_internal
