// Axial, coronal and sagittal slices of a volume (docs/protocol.md "slice", issue 12).
//
// A slice is a plane of voxels normal to one world axis, in the world the 3D view shows (the
// file's orientation, then --up): sagittal is normal to world x, coronal to world z and axial
// to world y, which for a NIfTI or NRRD scan are patient left, anterior and superior. Each is
// drawn as a radiologist reads it, as seen from the default camera's side where it has one:
//   coronal:  seen from the front (+z); image right = +x (patient left), image up = +y
//   axial:    seen from below (the feet); image right = +x, image up = +z (anterior)
//   sagittal: seen from +x (the patient's left); image right = -z (posterior), image up = +y
// A slice's values are in the file's units (FileValueMap); where each pixel's voxel lies in
// the file's index space is given by SliceGeometry, so a caller maps a pixel to its voxel
// (i, j, k) and, with VolumeData::physical, to its physical coordinate.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "volume/volume_io.h"

namespace ibrac {

enum class SliceOrientation { kSagittal, kCoronal, kAxial };

const char* slice_orientation_name(SliceOrientation o);  // "sagittal", "coronal", "axial"
std::optional<SliceOrientation> parse_slice_orientation(std::string_view name);

// The most pixels one slice may have: a slice is copied out of the volume for a client, and
// its size must stay far below what a session may hold (16 MiB of float32 values).
inline constexpr int64_t kMaxSlicePixels = int64_t{1} << 22;

// Pixel (u, v) of a slice (u to the right, v down, both from 0) shows the voxel with file
// index origin + u * right + v * down; right and down are unit steps along file axes.
struct SliceGeometry {
  SliceOrientation orientation = SliceOrientation::kAxial;
  int position = 0;  // along the slice's normal world axis, 0 at its low (-) side
  int count = 0;     // positions along that axis
  int width = 0, height = 0;
  int origin[3] = {0, 0, 0};
  int right[3] = {0, 0, 0};
  int down[3] = {0, 0, 0};
  // The file axis along the slice's normal, and whether its index rises (+1) or falls (-1)
  // with the position: the index there is origin[normal_axis].
  int normal_axis = 0;
  int normal_step = 1;
  double pixel_spacing[2] = {1, 1};  // voxel spacing along right and down (the file's units)
};

// How many slices of orientation o a volume has.
int slice_count(const VolumeOrientation& world, const VolumeGrid& grid, SliceOrientation o);

// The geometry of slice `position` of orientation o; `world` is how the volume's axes sit in
// the world (VolumeRenderer::world_orientation). Fails, with a message naming the range, on a
// position outside 0..count-1, and on a slice larger than kMaxSlicePixels.
[[nodiscard]] StatusOr<SliceGeometry> slice_geometry(const VolumeOrientation& world,
                                                     const VolumeGrid& grid, SliceOrientation o,
                                                     int position);

// The slice's values in the file's units, row by row from the top: width * height of them.
std::vector<float> slice_values(const VolumeData& data, const SliceGeometry& g);

}  // namespace ibrac
