#include "cli/cli_scene_options.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "cli/cli_clip_options.h"
#include "scene/camera_path.h"
#include "scene/render_settings.h"
#include "volume/transfer_function.h"
#include "volume/volume_io.h"

namespace ibrac::cli {
namespace {

// Parses a whole decimal integer; false on garbage, signs other than '-', or overflow.
bool parse_int(const std::string& text, long long* out) {
  if (text.empty() || text.size() > 18) return false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (!(c >= '0' && c <= '9') && !(i == 0 && c == '-')) return false;
  }
  if (text == "-") return false;
  errno = 0;
  *out = std::strtoll(text.c_str(), nullptr, 10);
  return errno == 0;
}

std::vector<std::string> split_x(const std::string& text) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == 'x' || text[i] == 'X') {
      parts.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  return parts;
}

// Whether load_scene() reads the file as raw voxels (volume_scene.h: a .raw name, or any name
// no loader claims once --dims is given).
bool reads_as_raw(const std::string& spec, const RawVolumeOptions& raw) {
  const VolumeFormat format = volume_format_from_path(spec);
  return format == VolumeFormat::kRaw || (raw.given && format == VolumeFormat::kUnknown);
}

// --tf is "auto", a preset, or a file. A word that is none of them is a mistyped preset (a
// bad command line); a missing path like skin.tf is a missing data file, left to the loader.
Status check_tf_option(const std::string& tf) {
  const std::vector<std::string>& presets = TransferFunction::preset_names();
  if (tf == "auto" || std::find(presets.begin(), presets.end(), tf) != presets.end())
    return Status::Ok();
  std::error_code ec;
  if (tf.find_first_of("/.") != std::string::npos || std::filesystem::exists(tf, ec))
    return Status::Ok();
  std::string names = "auto";
  for (const std::string& n : presets) names += ", " + n;
  return invalid_argument("--tf: no preset named '" + tf + "' (" + names + ", or a .tf file)");
}

// The PathSpec of --path, --frames and --step.
PathSpec path_spec_of(const PathCli& p) {
  PathSpec spec;
  spec.kind = p.path;
  spec.frames = p.frames;
  spec.frames_given = p.frames_given;
  spec.step_degrees = p.step;
  spec.step_given = p.step_given;
  spec.turns = p.turns;
  return spec;
}

// The library's path and camera errors start with the field's name (camera_path.h); on the
// command line they name the flag it came from.
Status with_flag(const Status& s) {
  static const std::pair<const char*, const char*> kFlags[] = {{"kind: ", "--path: "},
                                                               {"frames: ", "--frames: "},
                                                               {"step_degrees: ", "--step: "},
                                                               {"turns: ", "--turns: "},
                                                               {"camera: ", "--camera: "}};
  for (const auto& [field, flag] : kFlags) {
    if (s.message().rfind(field, 0) == 0)
      return Status(s.code(), flag + s.message().substr(std::string(field).size()));
  }
  return s;
}

// How the camera options may combine.
Status check_path_combination(const PathCli& p) {
  if (!p.camera.empty() && !p.path.empty())
    return invalid_argument("--camera: renders one frame and cannot be combined with --path");
  if (p.path.empty() && p.frames_given)
    return invalid_argument("--frames: needs --path (without it one frame is rendered)");
  if (p.path.empty() && p.turns != 0.0)
    return invalid_argument(
        "--turns: needs --path orbit or zoom (without it one frame is rendered)");
  return Status::Ok();
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::string wrap_help(const std::string& text, size_t width) {
  std::string out, line;
  std::istringstream words(text);
  std::string word;
  while (words >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  return out + line;
}

void add_scene_options(CLI::App* app, SceneCli* s) {
  const char* scene_group = "Scene";
  app->add_option("--scene", s->scene,
                  wrap_help("What to render: builtin:volume (a procedural volume), builtin:mesh "
                            "(a procedural mesh scene), or a data file: volumes .den .nii "
                            ".nii.gz .nrrd .raw, meshes .obj .ply .stl .gltf .glb (optionally "
                            ".gz). Default: builtin:volume"))
      ->type_name("SCENE")
      ->group(scene_group);
  app->add_option("--size", s->size,
                  wrap_help("Image size WIDTHxHEIGHT in pixels, each 1..8192. Default: 512x512"))
      ->type_name("WxH")
      ->group(scene_group);
  const char* quality_group = "Rendering quality (the cost per pixel)";
  app->add_option("--quality", s->quality,
                  wrap_help("Preset: 'fast' (volume step 1 voxel; meshes without ambient "
                            "occlusion or reflections) or 'high' (volume step 0.5 voxel; meshes "
                            "with 16 ambient-occlusion rays and one mirror bounce). The options "
                            "below override single knobs of the preset. Default: high"))
      ->type_name("fast|high")
      ->group(quality_group);
  app->add_option_function<double>(
         "--sample-step", [s](double v) { s->step = v; },
         wrap_help("Volumes: ray-marching step in voxels, 0.05..8. Default: from --quality "
                   "(0.5 high, 1 fast)"))
      ->type_name("VOXELS")
      ->group(quality_group);
  app->add_option_function<int>(
         "--ao", [s](int v) { s->ao = v; },
         wrap_help("Meshes: ambient-occlusion rays per pixel, 0..1024, 0 is off. Default: "
                   "from --quality (16 high, 0 fast)"))
      ->type_name("N")
      ->group(quality_group);
  app->add_option_function<int>(
         "--bounces", [s](int v) { s->bounces = v; },
         wrap_help("Meshes: mirror reflection depth, 0..16, 0 is off. Default: from --quality "
                   "(1 high, 0 fast)"))
      ->type_name("N")
      ->group(quality_group);
  app->add_option_function<int>(
         "--spp", [s](int v) { s->spp = v; },
         wrap_help("Meshes: anti-aliasing, rays per pixel at fixed places inside it, averaged, "
                   "1.." +
                   std::to_string(kMaxSamplesPerPixel) +
                   "; the render costs that many times more. Default: 1 (one ray through the "
                   "center)"))
      ->type_name("N")
      ->group(quality_group);
  app->add_option("--pixel-filter", s->pixel_filter,
                  wrap_help("Meshes, with --spp above 1: where a pixel's rays lie, 'box' (inside "
                            "the pixel) or 'tent' (over its 2x2 neighbourhood, denser at its "
                            "center: a little softer, and derived frames warp its edges with "
                            "less error). Default: box"))
      ->type_name("box|tent")
      ->group(quality_group);
  app->add_option_function<double>(
         "--silhouette-margin", [s](double v) { s->silhouette_margin = v; },
         wrap_help("Meshes: a pixel that shows nothing but lies within PIXELS (0..4) of a "
                   "surface gets that surface's depth in the references, so that derived frames "
                   "do not prove a miss just outside an anti-aliased outline; 0 is off. "
                   "Default: 0"))
      ->type_name("PIXELS")
      ->group(quality_group);
  app->add_flag("--mark-silhouettes", s->mark_silhouettes,
                wrap_help("Meshes: mark outlines in each reference (pixels whose rays see two "
                          "surfaces or nothing, and those --silhouette-margin gave a depth) like "
                          "view-dependent pixels, so that derived frames render them instead of "
                          "warping them (docs/bitstream.md 6.8). Default: off"))
      ->group(quality_group);
  app->add_option(
         "--view-dependent", s->view_dependent,
         wrap_help("Meshes: mark in each reference the pixels whose view-dependent light (specular "
                   "highlights, a mirror's image of another surface; linear, 0..1 of full scale) "
                   "reaches THRESHOLD, so that the derived frames render them instead of warping "
                   "them (docs/bitstream.md 6.8); 'off' marks none. Default: " +
                   (kDefaultViewDependentThreshold > 0 ? fmt(kDefaultViewDependentThreshold)
                                                       : std::string("off"))))
      ->type_name("THRESHOLD|off")
      ->group(quality_group);
  app->add_flag_callback(
         "--no-shadows", [s] { s->shadows = false; },
         wrap_help("Meshes: no shadow rays towards the lights. Default: shadows on"))
      ->group(quality_group);
  app->add_flag_callback(
         "--no-shading", [s] { s->shading = false; },
         wrap_help("Volumes: no gradient (Blinn-Phong) shading, emission and absorption only. "
                   "Default: shading on"))
      ->group(quality_group);
  app->add_flag_callback(
         "--no-skipping", [s] { s->skipping = false; },
         wrap_help("Volumes: no empty-space skipping; the same image, slower. Default: "
                   "skipping on"))
      ->group(quality_group);
  app->add_option_function<double>(
         "--depth-opacity", [s](double v) { s->depth_opacity = v; },
         wrap_help("Volumes: a pixel's depth is where accumulated opacity first crosses this "
                   "level, in (0, 1); pixels that never reach it have no depth. Default: 0.05"))
      ->type_name("LEVEL")
      ->group(quality_group);
  app->add_option_function<std::string>(
         "--tf",
         [s](const std::string& v) {
           if (v == "list") {
             print_tf_presets();
             throw CLI::Success();  // like --help: print and exit 0
           }
           s->tf = v;
         },
         wrap_help("Volumes: transfer function, a preset name or a .tf file; 'list' prints "
                   "the presets, `ibrac tf show NAME` prints one as a .tf file. Default: auto "
                   "(chosen from the data)"))
      ->type_name("NAME|FILE|list")
      ->group(quality_group);
  const char* view_group = "Orientation and lighting";
  app->add_option("--up", s->up,
                  wrap_help("The data's up axis, turned to point up on screen: x, y, z, -x, -y "
                            "or -z (a Z-up STL or CAD part stands upright with --up z). "
                            "builtin:mesh is y-up by construction and ignores it. Default: y"))
      ->type_name("AXIS")
      ->group(view_group);
  app->add_option("--floor", s->floor,
                  wrap_help("Meshes from files: the checkered floor under the model, on or "
                            "off. Default: on"))
      ->type_name("on|off")
      ->group(view_group);
  app->add_option("--light", s->light,
                  wrap_help("'fixed' (the scene's lights stay in place while the camera moves) "
                            "or 'headlight' (one light above and left of the camera, turning "
                            "with it: every side is lit, but every view shades differently, "
                            "which costs the codec bits). Default: fixed"))
      ->type_name("fixed|headlight")
      ->group(view_group);
  app->add_option("--clip-box", s->clip_box,
                  wrap_help("Keep only the box x0,y0,z0,x1,y1,z1 of the model, each a fraction "
                            "0..1 of its bounds along world x, y, z (after --up); a mesh's floor "
                            "is never cut. Example: 0,0,0,1,1,0.5 cuts away the front (+z) half. "
                            "Default: none"))
      ->type_name("X0,Y0,Z0,X1,Y1,Z1")
      ->group(view_group);
  app->add_option("--clip-plane", s->clip_plane,
                  wrap_help("Cut away the side of a plane that its normal nx,ny,nz points to; "
                            "d is the plane's offset from the model's center in bounding radii, "
                            "-1..1 (0: through the center). Example: 0,0,1,0 cuts away the "
                            "front half. Default: none"))
      ->type_name("NX,NY,NZ,D")
      ->group(view_group);
  const char* raw_group = "Raw volumes (.raw files carry no header)";
  app->add_option("--dims", s->dims,
                  wrap_help("Grid size WxHxD of a .raw volume, x varies fastest. Required for "
                            ".raw files"))
      ->type_name("WxHxD")
      ->group(raw_group);
  app->add_option("--type", s->type,
                  wrap_help("Voxel type of a .raw volume: uint8, uint16 or float32. Default: "
                            "uint8"))
      ->type_name("TYPE")
      ->group(raw_group);
  app->add_flag("--big-endian", s->big_endian,
                wrap_help("A .raw volume's multi-byte voxels are big-endian. Default: "
                          "little-endian"))
      ->group(raw_group);
}

void print_tf_presets() {
  std::printf("%-10s %s\n", "auto", TransferFunction::preset_description("auto").c_str());
  for (const std::string& name : TransferFunction::preset_names())
    std::printf("%-10s %s\n", name.c_str(), TransferFunction::preset_description(name).c_str());
}

void add_path_options(CLI::App* app, PathCli* p) {
  const char* group = "Camera (docs/camera-paths.md)";
  app->add_option("--path", p->path,
                  wrap_help("Render a camera path instead of one frame: 'orbit' (turn around the "
                            "vertical axis through the scene's center), 'zoom' (turn while "
                            "moving in to 55% of the distance), 'swing' (sway 30 degrees left "
                            "and right), or a key-frame FILE.json. Default: none, one frame "
                            "from the default viewpoint"))
      ->type_name("orbit|zoom|swing|FILE.json")
      ->group(group);
  app->add_option_function<int>(
         "--frames",
         [p](int v) {
           p->frames = v;
           p->frames_given = true;
         },
         wrap_help("Number of frames of the --path, 1..100000. Default: 60 (a key-frame file: "
                   "its last key frame + 1)"))
      ->type_name("N")
      ->group(group);
  app->add_option_function<double>(
         "--step",
         [p](double v) {
           p->step = v;
           p->step_given = true;
         },
         wrap_help("Degrees the camera turns per frame on orbit and zoom, and near the "
                   "middle of the arc on swing. Default: 2"))
      ->type_name("DEG")
      ->group(group);
  app->add_option("--turns", p->turns,
                  wrap_help("Full turns of orbit and zoom (negative: the other way), e.g. 1 for "
                            "a fly-around that loops. The frames follow from --step (1 turn at "
                            "the default 2 degrees: 180 frames), or the step from --frames; give "
                            "at most one of them. Default: none, --frames x --step degrees"))
      ->type_name("N")
      ->group(group);
  app->add_option("--camera", p->camera,
                  wrap_help("Render one frame from this camera: "
                            "\"eye=X,Y,Z;target=X,Y,Z[;up=X,Y,Z][;fov=DEG]\" in world units; up "
                            "defaults to 0,1,0, fov is the vertical field of view in degrees, "
                            "default 40. Excludes --path. Default: the default viewpoint (front, "
                            "15 degrees above, whole scene in view)"))
      ->type_name("SPEC")
      ->group(group);
}

StatusOr<std::pair<int, int>> parse_size(const std::string& text) {
  const std::vector<std::string> parts = split_x(text);
  long long w = 0, h = 0;
  if (parts.size() != 2 || !parse_int(parts[0], &w) || !parse_int(parts[1], &h))
    return invalid_argument("--size: expected WIDTHxHEIGHT such as 512x512, got '" + text + "'");
  if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide)
    return invalid_argument("--size: width and height must be 1.." + std::to_string(kMaxImageSide) +
                            ", got '" + text + "'");
  return std::pair<int, int>{static_cast<int>(w), static_cast<int>(h)};
}

StatusOr<SceneOptions> scene_options_from_cli(const SceneCli& s) {
  if (s.scene.empty()) return invalid_argument("--scene: empty scene name");
  SceneOptions options;
  if (s.quality == "fast") {
    options.render = settings_for_quality(Quality::kFast);
  } else if (s.quality == "high") {
    options.render = settings_for_quality(Quality::kHigh);
  } else {
    return invalid_argument("--quality: expected fast or high, got '" + s.quality + "'");
  }
  if (s.step) {
    if (!(*s.step >= 0.05 && *s.step <= 8.0))
      return invalid_argument("--sample-step: must be 0.05..8 voxels, got " + fmt(*s.step));
    options.render.volume.step_voxels = *s.step;
  }
  if (s.ao) {
    if (*s.ao < 0 || *s.ao > 1024)
      return invalid_argument("--ao: must be 0..1024 rays per pixel, got " + std::to_string(*s.ao));
    options.render.mesh.ao_samples = *s.ao;
  }
  if (s.bounces) {
    if (*s.bounces < 0 || *s.bounces > 16)
      return invalid_argument("--bounces: must be 0..16, got " + std::to_string(*s.bounces));
    options.render.mesh.max_bounces = *s.bounces;
  }
  if (s.spp) {
    if (*s.spp < 1 || *s.spp > kMaxSamplesPerPixel)
      return invalid_argument("--spp: must be 1.." + std::to_string(kMaxSamplesPerPixel) +
                              " rays per pixel, got " + std::to_string(*s.spp));
    options.render.mesh.samples_per_pixel = *s.spp;
  }
  if (s.pixel_filter == "tent") {
    options.render.mesh.pixel_filter = PixelFilter::kTent;
  } else if (!s.pixel_filter.empty() && s.pixel_filter != "box") {
    return invalid_argument("--pixel-filter: expected box or tent, got '" + s.pixel_filter + "'");
  }
  if (s.silhouette_margin) {
    if (!(*s.silhouette_margin >= 0 && *s.silhouette_margin <= kMaxSilhouetteMargin))
      return invalid_argument("--silhouette-margin: must be 0..4 pixels, got " +
                              fmt(*s.silhouette_margin));
    options.render.mesh.silhouette_margin = *s.silhouette_margin;
  }
  options.render.mesh.mark_silhouettes = s.mark_silhouettes;
  if (s.view_dependent == "off") {
    options.render.mesh.view_dependent_threshold = 0;
  } else if (!s.view_dependent.empty()) {
    char* end = nullptr;
    const double t = std::strtod(s.view_dependent.c_str(), &end);
    if (end == s.view_dependent.c_str() || *end != '\0' || !(t > 0 && t <= 16))
      return invalid_argument("--view-dependent: expected a threshold in (0, 16] or off, got '" +
                              s.view_dependent + "'");
    options.render.mesh.view_dependent_threshold = t;
  }
  if (s.shadows) options.render.mesh.shadows = *s.shadows;
  if (s.shading) options.render.volume.shading = *s.shading;
  if (s.skipping) options.render.volume.empty_space_skipping = *s.skipping;
  if (s.depth_opacity) {
    if (!(*s.depth_opacity > 0 && *s.depth_opacity < 1))
      return invalid_argument("--depth-opacity: must be in (0, 1), got " +
                              std::to_string(*s.depth_opacity));
    options.render.volume.depth_opacity = *s.depth_opacity;
  }
  if (!s.tf.empty()) {
    IBRAC_RETURN_IF_ERROR(check_tf_option(s.tf));
    options.render.volume.transfer_function = s.tf;
  }

  const std::optional<UpAxis> up = parse_up_axis(s.up);
  if (!up) return invalid_argument("--up: expected x, y, z, -x, -y or -z, got '" + s.up + "'");
  options.render.volume.up = *up;
  options.render.mesh.up = *up;
  if (s.floor != "on" && s.floor != "off")
    return invalid_argument("--floor: expected on or off, got '" + s.floor + "'");
  options.render.mesh.floor = s.floor == "on";
  if (s.light != "fixed" && s.light != "headlight")
    return invalid_argument("--light: expected fixed or headlight, got '" + s.light + "'");
  options.render.volume.headlight = s.light == "headlight";
  options.render.mesh.headlight = s.light == "headlight";
  IBRAC_ASSIGN_OR_RETURN(const ClipSettings clip, parse_clip_options(s.clip_box, s.clip_plane));
  options.render.volume.clip = clip;
  options.render.mesh.clip = clip;

  if (!s.dims.empty()) {
    const std::vector<std::string> parts = split_x(s.dims);
    if (parts.size() != 3)
      return invalid_argument("--dims: expected WxHxD such as 256x256x128, got '" + s.dims + "'");
    for (int i = 0; i < 3; ++i) {
      long long v = 0;
      if (!parse_int(parts[i], &v) || v < 1 || v > 65535)
        return invalid_argument("--dims: each size must be an integer 1..65535, got '" + s.dims +
                                "'");
      options.raw.dims[i] = static_cast<int>(v);
    }
    options.raw.given = true;
  }
  if (s.type == "uint8") {
    options.raw.type = RawType::kUint8;
  } else if (s.type == "uint16") {
    options.raw.type = RawType::kUint16;
  } else if (s.type == "float32") {
    options.raw.type = RawType::kFloat32;
  } else {
    return invalid_argument("--type: expected uint8, uint16 or float32, got '" + s.type + "'");
  }
  options.raw.big_endian = s.big_endian;
  return options;
}

StatusOr<Scene> load_scene_from_cli(const SceneCli& s) {
  IBRAC_ASSIGN_OR_RETURN(SceneOptions options, scene_options_from_cli(s));
  StatusOr<Scene> scene = load_scene(s.scene, options);
  if (scene.ok() || !reads_as_raw(s.scene, options.raw)) return scene;
  // The library names the fields of RawVolumeOptions ("raw volume: dims ..."); here they get
  // the flags they came from. A missing or unreadable file needs no flag.
  const Status& error = scene.status();
  if (error.code() == StatusCode::kNotFound || error.code() == StatusCode::kIo) return error;
  if (!options.raw.given)
    return invalid_argument(s.scene + ": a raw volume needs --dims WxHxD (and --type, " +
                            "--big-endian unless its voxels are uint8)");
  return Status(error.code(), error.message() + " (read as --dims " + s.dims + " --type " + s.type +
                                  (s.big_endian ? " --big-endian" : "") + ")");
}

StatusOr<std::vector<Camera>> cameras_from_cli(const PathCli& p, const Aabb& bounds,
                                               const Aabb& framing, int width, int height) {
  IBRAC_RETURN_IF_ERROR(check_path_combination(p));
  if (!p.camera.empty()) {
    StatusOr<Camera> c = parse_camera(p.camera, width, height);
    if (!c.ok()) return with_flag(c.status());
    return std::vector<Camera>{*c};
  }
  if (!p.path.empty()) {
    StatusOr<std::vector<Camera>> cameras =
        make_camera_path(path_spec_of(p), bounds, width, height);
    if (!cameras.ok()) return with_flag(cameras.status());
    return cameras;
  }
  return std::vector<Camera>{default_camera(framing, width, height)};
}

Status check_path_cli(const PathCli& p, int width, int height) {
  IBRAC_RETURN_IF_ERROR(check_path_combination(p));
  if (!p.camera.empty()) return with_flag(parse_camera(p.camera, width, height).status());
  if (!p.path.empty()) return with_flag(check_path_spec(path_spec_of(p)));
  return Status::Ok();
}

Status validate_path_cli(const PathCli& p, int width, int height) {
  // Paths depend on the bounds only through their center and scale, never in what they accept.
  Aabb unit;
  unit.extend(Vec3{-1, -1, -1});
  unit.extend(Vec3{1, 1, 1});
  return cameras_from_cli(p, unit, unit, width, height).status();
}

}  // namespace ibrac::cli
