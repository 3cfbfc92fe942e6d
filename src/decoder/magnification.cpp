// Section 6.9 of docs/bitstream.md.
#include "decoder/magnification.h"

#include "decoder/possible_hits.h"

namespace ibrac {

bool magnified_beyond(const Reference& ref, const Camera& camera, int x, int y, double t,
                      int limit_code) {
  if (limit_code == 0) return false;
  const Camera& r = ref.camera;
  // The estimated point's view depth in the reference: 6.2's h0w + t * h1w.
  const double h0w = dot(camera.position - r.position, r.forward);
  const double h1w = dot(camera.pixel_ray(x, y), r.forward);
  const double z_ref = h0w + t * h1w;
  // focal_N * z_R / (focal_R * t) > limit / 64, without a division.
  const double seen = static_cast<double>(kMagnificationUnit) * camera.focal * z_ref;
  const double allowed = static_cast<double>(limit_code) * r.focal * t;
  return seen > allowed;
}

void apply_magnification_limit(const Reference& ref, const WalkParams& params, const Camera& camera,
                               Extraction* ex) {
  if (params.magnification == 0 || camera == ref.camera) return;
  demote_definite_hits(ex, PossibleReason::kMagnified, [&](int x, int y, size_t i) {
    return magnified_beyond(ref, camera, x, y, ex->depth[i], params.magnification);
  });
}

}  // namespace ibrac
