// Scene: a loaded data set with its model renderer, and load_scene(), which turns a scene
// spec from the command line ("builtin:volume", "brainsmall.den", "bunny.obj", ...) into one.
//
// Loaders read untrusted files: every failure is a Status naming the file and what is wrong;
// no header's claim is allocated before it is checked against the file's real size.
#pragma once

#include <memory>
#include <string>

#include "base/status.h"
#include "render/model_renderer.h"
#include "scene/render_settings.h"
#include "volume/volume_options.h"

namespace ibrac {

// What load_scene() needs besides the spec: the settings of both renderers (only the one the
// scene uses matters) and the layout of raw voxel files.
struct SceneOptions {
  RenderSettings render;
  RawVolumeOptions raw;
};

struct Scene {
  std::string name;  // the spec it was loaded from
  std::shared_ptr<const ModelRenderer> renderer;
};

// builtin:volume, builtin:mesh, or a file path (format by extension; .gz allowed).
StatusOr<Scene> load_scene(const std::string& spec, const SceneOptions& options);

}  // namespace ibrac
