#include "scene/scene.h"

#include <filesystem>
#include <system_error>

#include "mesh/mesh_scene.h"
#include "volume/volume_scene.h"

namespace ibrac {

StatusOr<Scene> load_scene(const std::string& spec, const SceneOptions& options) {
  Scene scene;
  scene.name = spec;
  if (spec == "builtin:volume") {
    // Not make_builtin_volume(), which falls back silently: a bad --tf must be an error.
    IBRAC_ASSIGN_OR_RETURN(scene.renderer, load_builtin_volume(options.render.volume));
    return scene;
  }
  if (spec == "builtin:mesh") {
    scene.renderer = make_builtin_mesh(options.render.mesh);
    return scene;
  }
  if (spec.rfind("builtin:", 0) == 0)
    return invalid_argument(spec + ": unknown built-in scene (expected builtin:volume or " +
                            "builtin:mesh)");
  if (spec.empty())
    return invalid_argument("empty scene spec (expected builtin:volume, builtin:mesh or a file)");

  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(spec, ec);
  if (!std::filesystem::exists(st)) return not_found(spec + ": no such file");
  if (std::filesystem::is_directory(st)) return invalid_argument(spec + ": is a directory");

  if (is_volume_file(spec, options.raw)) {
    IBRAC_ASSIGN_OR_RETURN(scene.renderer,
                           load_volume_scene(spec, options.raw, options.render.volume));
    return scene;
  }
  if (is_mesh_file(spec)) {
    IBRAC_ASSIGN_OR_RETURN(scene.renderer, load_mesh_scene(spec, options.render.mesh));
    return scene;
  }
  return unsupported(spec +
                     ": unknown format (expected .den .nii .nii.gz .nrrd .raw or .obj .ply .stl "
                     ".gltf .glb, optionally .gz)");
}

}  // namespace ibrac
