// Volume loaders: VolPack .den, NIfTI-1 (.nii, .nii.gz), NRRD (.nrrd, .nhdr) and raw voxels
// (.raw, .raw.gz, or any file with RawVolumeOptions), all turned into one VolumeData.
//
// Files are untrusted. Every loader checks the header's claims (dimensions, sample type,
// payload size) against the bytes the file really holds BEFORE allocating anything the
// header asks for, caps the voxel count at kMaxVolumeVoxels, and reports problems as one-line
// Status messages that start with the path ("brain.den: header claims 128x128x84 = 1376256
// voxels but the file holds 1000 bytes after the header"). libnifti and teem only ever see
// files that passed these checks, and their own diagnostics are kept off stderr where the
// libraries allow it.
//
// Values are normalized to [0, 1]: 8-bit data by /255 (so that presets mean the same for
// every 8-bit scan), everything else by the data's own min..max. Voxel spacing comes from the
// header where the format has one; the orientation says which volume axis is world up.
#pragma once

#include <cstdint>
#include <string>

#include "base/status.h"
#include "fileio/file_format.h"
#include "volume/volume_geometry.h"
#include "volume/volume_options.h"
#include "volume/volume_scene.h"

namespace ibrac {

// Total voxels a file may describe (2^31); larger claims are rejected before allocation.
inline constexpr int64_t kMaxVolumeVoxels = int64_t{1} << 31;

// How the volume's index axes sit in the world: world axis w shows volume axis axis[w], with
// increasing index towards +w unless flip[w]. World +y is up, +z faces the default camera.
struct VolumeOrientation {
  int axis[3] = {0, 1, 2};
  bool flip[3] = {false, false, false};
};

struct VolumeData {
  VolumeGrid grid;
  VolumeOrientation orientation;
  std::string format;       // "den", "nifti", "nrrd", "raw", "builtin", "memory"
  std::string sample_type;  // type in the file: "uint8", "int16", "float32", ...
  std::string tf_hint;      // transfer function that "auto" resolves to ("" = analyze data)
  // What the normalized values and index axes mean in the file (volume_geometry.h); the
  // defaults (values as they are, index = position) suit volumes made in memory.
  FileValueMap file_values;
  IndexToPhysical physical;
};

enum class VolumeFormat { kUnknown, kDen, kNifti, kNrrd, kRaw };

// The format the path's extension names (case-insensitive; .nii.gz and .raw.gz included).
VolumeFormat volume_format_from_path(const std::string& path);

// Dispatches on the extension; a path with no known extension is raw when raw.given.
StatusOr<VolumeData> load_volume_file(const std::string& path, const RawVolumeOptions& raw);
// Loads the file as the volume format its bytes show (fileio/file_format.h), whatever its name.
StatusOr<VolumeData> load_volume_file_as(const std::string& path, const SniffedFile& as);

StatusOr<VolumeData> load_den(const std::string& path);
StatusOr<VolumeData> load_nifti(const std::string& path);
// The same, gzipped or not as `gzipped` says whatever the name ends with.
StatusOr<VolumeData> load_nifti(const std::string& path, bool gzipped);
StatusOr<VolumeData> load_nrrd(const std::string& path);
StatusOr<VolumeData> load_raw(const std::string& path, const RawVolumeOptions& raw);

// The procedural volume behind builtin:volume (builtin_volume.cpp), n^3 voxels.
VolumeData make_builtin_volume_data(int n);

// Maps the voxel axes of a medical data set to world axes, given for each voxel axis the
// anatomical direction its index increases towards, in RAS terms (+1/-1 times 1 = R, 2 = A,
// 3 = S). World +x is patient left, +y superior, +z anterior: the face looks at the default
// camera and the head is upright. Shared by the NIfTI and NRRD loaders.
VolumeOrientation orientation_from_ras(const int signed_ras_axis[3]);

}  // namespace ibrac
