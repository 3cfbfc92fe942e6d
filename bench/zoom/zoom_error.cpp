// Where a derived frame of builtin:mesh is wrong: its squared error against R_M's full render,
// split by what the pixel shows (docs/results.md, "builtin:mesh's zoom at 36 dB"):
//
//   ibrac_zoom_error --size 512x512 --path zoom --frames 120 --frame F --spp 4
//       [--pixel-filter tent] --derived DIR/frame_FFFF.png [--labels L.png] [--diff D.png]
//
// (the derived frame from `ibrac decode STREAM -o DIR/`; the options those of the encode).
//
// The regions, each pixel in the first that holds: silhouette (a 4-neighbour's depth differs
// by more than 2%, or one neighbour shows nothing), chrome (the chrome sphere), floor image (a
// ground pixel whose mirror shows another surface, the renderer's view-dependent mark of a
// variant without specular terms), highlight (specular light above 0.05, a variant without
// mirrors), checker edge (a ground pixel with both ground materials in its 3x3), other. The
// region images come from variants of the same geometry: one with flat colors per material.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "base/check.h"
#include "imageio/png.h"
#include "mesh/mesh_scene.h"
#include "render/model_renderer.h"
#include "scene/camera_path.h"
#include "scene/render_settings.h"

namespace ibrac {
namespace {

enum Region { kSilhouette, kChrome, kFloorImage, kHighlight, kCheckerEdge, kOther, kRegions };
const char* const kRegionName[] = {"silhouette", "chrome",       "floor image",
                                   "highlight",  "checker edge", "other"};
const Rgb8 kRegionColor[] = {{255, 255, 255}, {80, 160, 255},  {255, 200, 40},
                             {255, 60, 200},  {120, 255, 120}, {60, 60, 60}};
constexpr uint16_t kChromeMaterial = 4, kGroundA = 0, kGroundB = 1;  // builtin_mesh.cpp

struct Args {
  int width = 512, height = 512, frames = 120, frame = 1, spp = 4;
  bool tent = false;  // --pixel-filter tent
  std::string path = "zoom", derived, labels, diff;
};

bool parse(int argc, char** argv, Args* a) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--size") {
      if (std::sscanf(v.c_str(), "%dx%d", &a->width, &a->height) != 2) return false;
    } else if (k == "--path") {
      a->path = v;
    } else if (k == "--frames") {
      a->frames = std::atoi(v.c_str());
    } else if (k == "--frame") {
      a->frame = std::atoi(v.c_str());
    } else if (k == "--spp") {
      a->spp = std::atoi(v.c_str());
    } else if (k == "--pixel-filter") {
      if (v != "box" && v != "tent") return false;
      a->tent = v == "tent";
    } else if (k == "--derived") {
      a->derived = v;
    } else if (k == "--labels") {
      a->labels = v;
    } else if (k == "--diff") {
      a->diff = v;
    } else {
      return false;
    }
  }
  return !a->derived.empty() && argc % 2 == 1;
}

// The built-in scene with each material replaced by a flat color k/16 (no light, no mirror):
// its render's red channel names the material.
MeshScene flat_ids(MeshScene scene) {
  for (size_t k = 0; k < scene.mesh.materials.size(); ++k)
    scene.mesh.materials[k] = {Vec3(0.05 + 0.05 * k, 0, 0), 0, 1, 0};
  scene.ambient = Vec3(1, 1, 1);
  scene.lights = {PointLight{Vec3(0, 100, 0), Vec3(0, 0, 0)}};
  return scene;
}

std::vector<uint8_t> marks_of(MeshScene scene, MeshSettings settings, const Camera& camera) {
  settings.view_dependent_threshold = 0.05;
  auto renderer = make_mesh_renderer(std::move(scene), settings);
  IBRAC_CHECK(renderer.ok());
  ColorImage color;
  std::vector<uint8_t> marks;
  render_frame(**renderer, camera, &color, nullptr, nullptr, &marks);
  return marks;
}

int run(const Args& a) {
  PathSpec spec;
  spec.kind = a.path;
  spec.frames = a.frames;
  MeshSettings settings = settings_for_quality(Quality::kHigh).mesh;
  settings.samples_per_pixel = a.spp;
  if (a.tent) settings.pixel_filter = PixelFilter::kTent;
  auto full_renderer = make_mesh_renderer(builtin_mesh_scene(), settings);
  IBRAC_CHECK(full_renderer.ok());
  auto cameras = make_camera_path(spec, (*full_renderer)->bounds(), a.width, a.height);
  if (!cameras.ok() || a.frame < 0 || a.frame >= static_cast<int>(cameras->size())) {
    std::fprintf(stderr, "bad path or frame\n");
    return 2;
  }
  const Camera& camera = (*cameras)[a.frame];
  auto derived = read_png(a.derived);
  if (!derived.ok()) {
    std::fprintf(stderr, "%s\n", derived.status().message().c_str());
    return 1;
  }
  ColorImage full;
  DepthImage depth;
  render_frame(**full_renderer, camera, &full, &depth);

  MeshSettings flat = settings;
  flat.samples_per_pixel = 1;
  flat.ao_samples = 0;
  flat.max_bounces = 0;
  flat.shadows = false;
  auto id_renderer = make_mesh_renderer(flat_ids(builtin_mesh_scene()), flat);
  IBRAC_CHECK(id_renderer.ok());
  ColorImage ids;
  render_frame(**id_renderer, camera, &ids, nullptr);
  MeshScene mirrors_only = builtin_mesh_scene(), highlights_only = builtin_mesh_scene();
  for (Material& m : mirrors_only.mesh.materials) m.specular = 0;
  for (Material& m : highlights_only.mesh.materials) m.mirror = 0;
  const auto floor_image = marks_of(std::move(mirrors_only), settings, camera);
  const auto highlight = marks_of(std::move(highlights_only), settings, camera);

  const int w = a.width, h = a.height;
  // The material of a pixel: -1 for background.
  auto material = [&](int x, int y) {
    const float t = depth.at(x, y);
    if (!(t > 0) || !std::isfinite(t)) return -1;
    // flat color k/16 + 0.05 in linear light, sRGB-encoded: the nearest of the codes.
    int best = -1, best_d = 1 << 30;
    for (int k = 0; k < 8; ++k) {
      const double lin = 0.05 + 0.05 * k;
      const double s = lin <= 0.0031308 ? 12.92 * lin : 1.055 * std::pow(lin, 1 / 2.4) - 0.055;
      const int code = static_cast<int>(std::floor(s * 255 + 0.5));
      const int d = std::abs(code - ids.at(x, y).r);
      if (d < best_d) best_d = d, best = k;
    }
    return best;
  };
  std::vector<int> mat(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) mat[static_cast<size_t>(y) * w + x] = material(x, y);
  auto silhouette = [&](int x, int y) {
    const float t = depth.at(x, y);
    const int dx[] = {1, -1, 0, 0}, dy[] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int xn = x + dx[k], yn = y + dy[k];
      if (xn < 0 || yn < 0 || xn >= w || yn >= h) continue;
      const float tn = depth.at(xn, yn);
      const bool a_bg = !(t > 0) || !std::isfinite(t), n_bg = !(tn > 0) || !std::isfinite(tn);
      if (a_bg != n_bg) return true;
      if (!a_bg && std::abs(t - tn) > 0.02 * std::max(t, tn)) return true;
    }
    return false;
  };
  double err[kRegions] = {}, total = 0;
  size_t count[kRegions] = {};
  ColorImage labels(w, h), diff(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const int m = mat[i];
      bool edge = false;
      if (m == kGroundA || m == kGroundB) {
        bool a_seen = false, b_seen = false;
        for (int yy = std::max(0, y - 1); yy <= std::min(h - 1, y + 1); ++yy)
          for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx) {
            a_seen |= mat[static_cast<size_t>(yy) * w + xx] == kGroundA;
            b_seen |= mat[static_cast<size_t>(yy) * w + xx] == kGroundB;
          }
        edge = a_seen && b_seen;
      }
      Region r = kOther;
      if (silhouette(x, y))
        r = kSilhouette;
      else if (m == kChromeMaterial)
        r = kChrome;
      else if ((m == kGroundA || m == kGroundB) && floor_image[i])
        r = kFloorImage;
      else if (highlight[i])
        r = kHighlight;
      else if (edge)
        r = kCheckerEdge;
      const Rgb8 p = full[i], q = (*derived)[i];
      const double e =
          (p.r - q.r) * (p.r - q.r) + (p.g - q.g) * (p.g - q.g) + (p.b - q.b) * (p.b - q.b);
      err[r] += e;
      total += e;
      ++count[r];
      labels[i] = kRegionColor[r];
      auto amp = [](int d) { return static_cast<uint8_t>(std::min(255, 4 * std::abs(d))); };
      diff[i] = {amp(p.r - q.r), amp(p.g - q.g), amp(p.b - q.b)};
    }
  }
  const double n = 3.0 * w * h;
  std::printf("frame %d: PSNR %.2f dB\n", a.frame, 10 * std::log10(255.0 * 255.0 * n / total));
  std::printf("%-13s %8s %8s %12s %14s\n", "region", "pixels", "share", "error share",
              "PSNR if exact");
  for (int r = 0; r < kRegions; ++r)
    std::printf("%-13s %8zu %7.2f%% %11.1f%% %11.2f dB\n", kRegionName[r], count[r],
                100.0 * count[r] / (w * h), 100.0 * err[r] / total,
                10 * std::log10(255.0 * 255.0 * n / (total - err[r])));
  if (!a.labels.empty()) IBRAC_CHECK(write_png(a.labels, labels).ok());
  if (!a.diff.empty()) IBRAC_CHECK(write_png(a.diff, diff).ok());
  return 0;
}

}  // namespace
}  // namespace ibrac

int main(int argc, char** argv) {
  ibrac::Args a;
  if (!ibrac::parse(argc, argv, &a)) {
    std::fprintf(stderr,
                 "usage: ibrac_zoom_error --derived PNG [--size WxH] [--path zoom] [--frames N] "
                 "[--frame F] [--spp N] [--pixel-filter box|tent] [--labels PNG] [--diff PNG]\n");
    return 2;
  }
  return ibrac::run(a);
}
