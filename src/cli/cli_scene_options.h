// The command-line options shared by every subcommand that renders (render, encode, serve):
// which scene, at what size and quality, and which cameras. One place defines them, so the
// options are spelled, documented and validated the same way everywhere.
//
// Options are only stored while CLI11 parses; all validation happens in the functions below,
// which return one-line invalid_argument Statuses starting with the option's name
// ("--size: ..."), which a subcommand reports as "ibrac: --size: ..." with exit code 2 when
// they come from its check of the command line (command.h).
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/camera.h"
#include "base/status.h"
#include "base/vec3.h"
#include "scene/scene.h"

namespace ibrac::cli {

// Largest width or height --size accepts.
inline constexpr int kMaxImageSide = 8192;

struct SceneCli {
  std::string scene = "builtin:volume";
  std::string size = "512x512";
  std::string quality = "high";
  // Individual knobs on top of the --quality preset; unset means "as the preset says".
  std::optional<double> step;               // --sample-step, volume ray step in voxels
  std::optional<int> ao;                    // --ao, ambient-occlusion rays per pixel (meshes)
  std::optional<int> bounces;               // --bounces, mirror reflection depth (meshes)
  std::optional<int> spp;                   // --spp, anti-aliasing rays per pixel (meshes)
  std::string pixel_filter;                 // --pixel-filter box|tent (meshes); empty: box
  std::optional<double> silhouette_margin;  // --silhouette-margin PIXELS (meshes)
  bool mark_silhouettes = false;            // --mark-silhouettes (meshes)
  std::string view_dependent;  // --view-dependent THRESHOLD|off (meshes); empty: the default
  std::optional<bool> shadows;
  std::optional<bool> shading;
  std::optional<bool> skipping;
  std::optional<double> depth_opacity;  // --depth-opacity, volumes
  std::string tf;                       // --tf, transfer function preset or file; empty: "auto"
  std::string up = "y";                 // --up, the data's up axis
  std::string floor = "on";             // --floor on|off, meshes
  std::string light = "fixed";          // --light fixed|headlight
  std::string clip_box;                 // --clip-box x0,y0,z0,x1,y1,z1; empty: none
  std::string clip_plane;               // --clip-plane nx,ny,nz,d; empty: none
  std::string dims;                     // --dims WxHxD for raw volumes; empty: not given
  std::string type = "uint8";
  bool big_endian = false;
};

struct PathCli {
  std::string path;    // --path; empty: no path
  std::string camera;  // --camera; empty: none
  int frames = 60;
  bool frames_given = false;  // key-frame files take their own length unless --frames is given
  double step = 2.0;          // --step, degrees per frame
  bool step_given = false;    // with --turns, --step sets the frame count
  double turns = 0.0;         // --turns, full turns of orbit and zoom; 0: not given
};

// Breaks a help text into lines of at most `width` characters for CLI11, which indents
// continuation lines but does not wrap.
std::string wrap_help(const std::string& text, size_t width = 66);

void add_scene_options(CLI::App* app, SceneCli* s);

// Prints the transfer-function presets, one per line with what each is for (--tf list, tf list).
void print_tf_presets();
void add_path_options(CLI::App* app, PathCli* p);

// "512x512" -> {512, 512}; rejects 0, negative, more than kMaxImageSide and garbage.
StatusOr<std::pair<int, int>> parse_size(const std::string& text);

// The SceneOptions the options describe (preset plus knobs), validated; reads no file. A --tf
// that is neither a preset nor a file and looks like a name (no '/' or '.') is refused here.
StatusOr<SceneOptions> scene_options_from_cli(const SceneCli& s);

// Builds the SceneOptions and loads the scene.
StatusOr<Scene> load_scene_from_cli(const SceneCli& s);

// Checks the camera options without reading a file: --camera, the path kind, --frames,
// --step and how they combine. Its errors are the command line's (exit code 2).
Status check_path_cli(const PathCli& p, int width, int height);

// Checks every camera option that does not depend on the scene, as check_path_cli() does, and
// reads a key-frame file, so that a broken one is reported before a large data set is loaded.
// cameras_from_cli() gives the same errors.
Status validate_path_cli(const PathCli& p, int width, int height);

// The cameras to render: --camera (one), --path (its frames, around `bounds`), neither:
// default_camera of `framing` (ModelRenderer::framing_bounds: a mesh file's part without its
// floor). The built-in paths keep framing the whole bounds, so that the rate-distortion figures
// of docs/results.md, taken on such paths, stay reproducible.
StatusOr<std::vector<Camera>> cameras_from_cli(const PathCli& p, const Aabb& bounds,
                                               const Aabb& framing, int width, int height);

}  // namespace ibrac::cli
