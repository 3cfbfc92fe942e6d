// Internal helpers of the volume loaders (volume_io*.cpp): dimension checks, the text of a
// header's payload claim, and sample normalization. Not part of the public API. Files are read
// with fileio/file_reader.h.
//
// The rule the loaders keep: nothing is allocated for a header's claim until the claim has
// been checked against the real size of the file (or, for gzip, while decompressing, growing
// only as the stream really delivers bytes: read_gzip_prefix).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "base/status.h"
#include "volume/volume_geometry.h"
#include "volume/volume_scene.h"

namespace ibrac::volume_internal {

enum class SampleType { kUint8, kInt8, kUint16, kInt16, kUint32, kInt32, kFloat32, kFloat64 };

int sample_size(SampleType t);
const char* sample_type_name(SampleType t);

bool ends_with_ci(const std::string& s, const std::string& suffix);

// dims each in [1, 65535] and the product at most kMaxVolumeVoxels; the message starts with
// `source` and says what was wrong, e.g. "header claims 0x128x84 voxels (every size must be
// >= 1)" or, for raw volumes, "raw volume: dims 0x128x84 voxels (...)".
Status check_dims(const int64_t dims[3], const std::string& source = "header claims");

std::string dims_string(const int64_t dims[3]);

// What a header says the payload holds: "4x3x2 uint16 = 48 bytes".
std::string payload_text(const int64_t dims[3], SampleType t);

// One sample of type T at p, byte-swapped when swap.
template <typename T>
T load_sample(const uint8_t* p, bool swap) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// Converts n samples of type t (byte-swapped when swap) to [0, 1]: 8-bit unsigned data by
// /255, other types by the data's min..max (NaN and inf count as the minimum). Uses all cores.
// `map`, if given, gets the stored samples the range maps to (raw_lo, raw_hi, integer), so that
// a normalized value can be turned back into the file's (FileValueMap::value).
std::vector<float> normalize_samples(const uint8_t* bytes, int64_t n, SampleType t, bool swap,
                                     FileValueMap* map = nullptr);

}  // namespace ibrac::volume_internal
