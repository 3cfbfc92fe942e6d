// Shared helpers of the codec tests: small real scenes built with the mesh renderer.
#pragma once

#include <memory>

#include "base/camera.h"
#include "mesh/mesh_scene.h"
#include "scene/render_settings.h"

namespace ibrac::testing {

inline RenderSettings fast_settings() {
  RenderSettings s = settings_for_quality(Quality::kFast);
  s.mesh.ao_samples = 0;
  s.mesh.max_bounces = 0;
  return s;
}

// A camera on a circle around the y axis through `center`, `degrees` from +z.
inline Camera orbit_camera(const Vec3& center, double distance, double degrees, int w, int h,
                           double focal) {
  const double a = degrees * 3.14159265358979323846 / 180.0;
  const Vec3 eye = center + Vec3{distance * std::sin(a), 0.0, distance * std::cos(a)};
  return look_at(eye, center, {0, 1, 0}, focal, w, h);
}

inline std::shared_ptr<const ModelRenderer> must(StatusOr<std::shared_ptr<const ModelRenderer>> r) {
  if (!r.ok()) {
    std::fprintf(stderr, "scene failed: %s\n", r.status().message().c_str());
    std::abort();
  }
  return r.value();
}

}  // namespace ibrac::testing
