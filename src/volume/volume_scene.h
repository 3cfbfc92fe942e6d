// The volume side of the model renderer R_M: what the scene layer and other engineers call.
//
// A volume scene is a scalar grid (loaded from a file or built procedurally), normalized to
// [0, 1], placed in a world box centered at the origin whose largest side is 2.0 units, and
// ray-cast with a transfer function (docs/transfer-functions.md). Every function here returns
// a Status for bad input (a file that is missing, truncated, or inconsistent) and never
// aborts; the renderers they return obey ModelRenderer's purity contract.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "base/status.h"
#include "base/vec3.h"
#include "render/model_renderer.h"
#include "volume/volume_options.h"

namespace ibrac {

// True for .den, .nii, .nii.gz, .nrrd, .nhdr, .raw, .raw.gz (case-insensitive), or any path
// when raw.given.
bool is_volume_file(const std::string& path, const RawVolumeOptions& raw);

// Loads the file and makes its renderer with `settings`. Self-describing formats (.den, .nii,
// .nii.gz, .nrrd, .nhdr) use their own headers; any other path is read as raw voxels laid out
// as `raw` says (which must then be given).
// `as`: the format the file's bytes show (fileio/file_format.h), read as that whatever its
// name says; null: by its extension.
struct SniffedFile;
StatusOr<std::shared_ptr<const ModelRenderer>> load_volume_scene(const std::string& path,
                                                                 const RawVolumeOptions& raw,
                                                                 const VolumeSettings& settings,
                                                                 const SniffedFile* as = nullptr);

// The procedural built-in volume (no file needed): about 160^3 voxels with structure at
// several scales, shown with the "builtin" transfer function when settings ask for "auto".
std::shared_ptr<const ModelRenderer> make_builtin_volume(const VolumeSettings& settings);
// The same, but a transfer function that cannot be loaded or settings out of range are an
// error instead of falling back to the defaults (make_builtin_volume cannot report them).
StatusOr<std::shared_ptr<const ModelRenderer>> load_builtin_volume(const VolumeSettings& settings);

// For tests and other engineers: a renderer over an in-memory volume.
struct VolumeGrid {
  int dims[3] = {0, 0, 0};
  Vec3 spacing{1, 1, 1};      // voxel size per axis, any unit (only ratios matter)
  std::vector<float> values;  // x fastest, normalized to [0,1]
};

// Volume axis i is world axis i (no reorientation). Fails on inconsistent grids
// (dims <= 0, values.size() != product of dims, non-positive spacing, values outside [0, 1]).
StatusOr<std::shared_ptr<const ModelRenderer>> make_volume_renderer(VolumeGrid grid,
                                                                    const VolumeSettings& settings);

}  // namespace ibrac
