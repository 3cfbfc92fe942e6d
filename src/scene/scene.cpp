#include "scene/scene.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>
#include <vector>

#include "fileio/file_format.h"

#include "mesh/mesh_scene.h"
#include "volume/volume_scene.h"

namespace ibrac {
namespace {

// True when the file's name says the format its bytes show (case-insensitive, ".gz" for
// gzip): then a loader's error needs no word on the format.
bool named_as(const std::string& path, const SniffedFile& sniffed) {
  std::string name = std::filesystem::path(path).filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (name.size() > 3 && name.ends_with(".gz") != sniffed.gzipped) return false;
  if (sniffed.gzipped) name.resize(name.size() - 3);
  std::vector<std::string> names = {file_format_extension(sniffed.format)};
  if (sniffed.format == FileFormat::kNrrd) names.push_back(".nhdr");
  for (const std::string& ext : names)
    if (name.ends_with(ext)) return true;
  return false;
}

}  // namespace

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

  // By content first: a format with magic bytes is read as what it is, whatever its name
  // (fileio/file_format.h); raw voxels (--dims given) and formats without magic (OBJ) go by
  // the extension.
  if (!options.raw.given) {
    IBRAC_ASSIGN_OR_RETURN(const SniffedFile sniffed, sniff_file(spec));
    if (sniffed.format != FileFormat::kUnknown) {
      const bool volume = is_volume_format(sniffed.format);
      StatusOr<std::shared_ptr<const ModelRenderer>> renderer =
          volume ? load_volume_scene(spec, options.raw, options.render.volume, &sniffed)
                 : load_mesh_scene(spec, options.render.mesh, &sniffed);
      if (!renderer.ok()) {
        const Status& e = renderer.status();
        // Say what the bytes are when the name says something else, or nothing.
        if (!named_as(spec, sniffed))
          return Status(e.code(),
                        e.message() + " (read as " + describe(sniffed) + ", which its bytes are)");
        return e;
      }
      scene.renderer = std::move(*renderer);
      return scene;
    }
  }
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
                     ": unknown format (expected .den .nii .nii.gz .nrrd .raw, or .obj .ply .stl "
                     ".gltf .glb .off or another mesh format assimp reads, optionally .gz)");
}

}  // namespace ibrac
