#include "volume/volume_slice.h"

#include <string>

namespace ibrac {

namespace {

// A direction in the world: an axis and a sign.
struct WorldDirection {
  int axis;
  int sign;
};

// The world axis a slice is normal to, and the world directions of its image right and down
// (volume_slice.h says why these).
struct SliceFrame {
  int normal;
  WorldDirection right, down;
};

SliceFrame frame_of(SliceOrientation o) {
  switch (o) {
    case SliceOrientation::kSagittal:
      return {0, {2, -1}, {1, -1}};
    case SliceOrientation::kCoronal:
      return {2, {0, 1}, {1, -1}};
    case SliceOrientation::kAxial:
      return {1, {0, 1}, {2, -1}};
  }
  return {1, {0, 1}, {2, -1}};
}

}  // namespace

const char* slice_orientation_name(SliceOrientation o) {
  switch (o) {
    case SliceOrientation::kSagittal:
      return "sagittal";
    case SliceOrientation::kCoronal:
      return "coronal";
    case SliceOrientation::kAxial:
      return "axial";
  }
  return "axial";
}

std::optional<SliceOrientation> parse_slice_orientation(std::string_view name) {
  if (name == "sagittal") return SliceOrientation::kSagittal;
  if (name == "coronal") return SliceOrientation::kCoronal;
  if (name == "axial") return SliceOrientation::kAxial;
  return std::nullopt;
}

int slice_count(const VolumeOrientation& world, const VolumeGrid& grid, SliceOrientation o) {
  return grid.dims[world.axis[frame_of(o).normal]];
}

StatusOr<SliceGeometry> slice_geometry(const VolumeOrientation& world, const VolumeGrid& grid,
                                       SliceOrientation o, int position) {
  const SliceFrame f = frame_of(o);
  SliceGeometry g;
  g.orientation = o;
  g.count = slice_count(world, grid, o);
  if (position < 0 || position >= g.count) {
    return invalid_argument(std::string(slice_orientation_name(o)) + " position must be 0.." +
                            std::to_string(g.count - 1) + ", got " + std::to_string(position));
  }
  g.position = position;
  // The slice's voxel along the normal: index rises towards +w unless the axis is flipped.
  const int na = world.axis[f.normal];
  g.origin[na] = world.flip[f.normal] ? g.count - 1 - position : position;
  g.normal_axis = na;
  g.normal_step = world.flip[f.normal] ? -1 : 1;
  // Along an in-plane direction: a unit index step, starting from the end it walks away from.
  const auto place = [&](WorldDirection d, int step[3], int* size, double* spacing) {
    const int a = world.axis[d.axis];
    const int s = world.flip[d.axis] ? -d.sign : d.sign;
    step[a] = s;
    g.origin[a] = s > 0 ? 0 : grid.dims[a] - 1;
    *size = grid.dims[a];
    *spacing = grid.spacing[a];
  };
  place(f.right, g.right, &g.width, &g.pixel_spacing[0]);
  place(f.down, g.down, &g.height, &g.pixel_spacing[1]);
  const int64_t pixels = int64_t{g.width} * g.height;
  if (pixels > kMaxSlicePixels) {
    return limit_exceeded(std::string(slice_orientation_name(o)) + " slice of " +
                          std::to_string(g.width) + "x" + std::to_string(g.height) +
                          " voxels is larger than the limit of " + std::to_string(kMaxSlicePixels) +
                          " pixels");
  }
  return g;
}

std::vector<float> slice_values(const VolumeData& data, const SliceGeometry& g) {
  const VolumeGrid& grid = data.grid;
  const int64_t stride[3] = {1, grid.dims[0], int64_t{grid.dims[0]} * grid.dims[1]};
  const auto offset = [&](const int v[3]) {
    return v[0] * stride[0] + v[1] * stride[1] + v[2] * stride[2];
  };
  const int64_t right = offset(g.right), down = offset(g.down);
  std::vector<float> out(static_cast<size_t>(int64_t{g.width} * g.height));
  size_t k = 0;
  for (int v = 0; v < g.height; ++v) {
    int64_t at = offset(g.origin) + v * down;
    for (int u = 0; u < g.width; ++u, at += right) {
      out[k++] = static_cast<float>(data.file_values.value(grid.values[static_cast<size_t>(at)]));
    }
  }
  return out;
}

}  // namespace ibrac
