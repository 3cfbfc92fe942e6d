#include "volume/volume_scene.h"

#include <cmath>
#include <utility>

#include "volume/transfer_function.h"
#include "volume/volume_io.h"
#include "volume/volume_io_util.h"
#include "volume/volume_renderer.h"

namespace ibrac {

bool is_volume_file(const std::string& path, const RawVolumeOptions& raw) {
  return raw.given || volume_format_from_path(path) != VolumeFormat::kUnknown;
}

namespace {

StatusOr<std::shared_ptr<const ModelRenderer>> make_renderer(VolumeData data,
                                                             const VolumeSettings& settings) {
  auto shared = std::make_shared<const VolumeData>(std::move(data));
  IBRAC_ASSIGN_OR_RETURN(
      TransferFunction tf,
      resolve_transfer_function(settings.transfer_function, shared->grid, shared->tf_hint));
  IBRAC_ASSIGN_OR_RETURN(std::shared_ptr<const VolumeRenderer> r,
                         VolumeRenderer::create(shared, std::move(tf), settings));
  return std::shared_ptr<const ModelRenderer>(std::move(r));
}

}  // namespace

StatusOr<std::shared_ptr<const ModelRenderer>> load_volume_scene(const std::string& path,
                                                                 const RawVolumeOptions& raw,
                                                                 const VolumeSettings& settings,
                                                                 const SniffedFile* as) {
  IBRAC_ASSIGN_OR_RETURN(VolumeData data,
                         as ? load_volume_file_as(path, *as) : load_volume_file(path, raw));
  return make_renderer(std::move(data), settings);
}

StatusOr<std::shared_ptr<const ModelRenderer>> make_volume_renderer(
    VolumeGrid grid, const VolumeSettings& settings) {
  int64_t count = 1;
  for (int i = 0; i < 3; ++i) {
    if (grid.dims[i] <= 0) return invalid_argument("volume grid: every size must be >= 1");
    count *= grid.dims[i];
  }
  if (static_cast<int64_t>(grid.values.size()) != count) {
    return invalid_argument("volume grid: " + std::to_string(grid.values.size()) + " values for " +
                            std::to_string(count) + " voxels");
  }
  for (float v : grid.values) {
    if (!(v >= 0.0f && v <= 1.0f)) {
      return invalid_argument("volume grid: values must lie in [0, 1]");
    }
  }
  VolumeData data;
  data.grid = std::move(grid);
  data.format = "memory";
  data.sample_type = "float32";
  return make_renderer(std::move(data), settings);
}

}  // namespace ibrac
