// Section 6.9 of docs/bitstream.md.
#include "decoder/magnification.h"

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
  const int w = ex->width, h = ex->height;
  bool changed = false;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (ex->cls[i] != PixelClass::kDefiniteHit) continue;
      if (!magnified_beyond(ref, camera, x, y, ex->depth[i], params.magnification)) continue;
      ex->cls[i] = PixelClass::kPossibleHit;
      ex->reason[i] = PossibleReason::kMagnified;
      changed = true;
    }
  if (!changed) return;
  ex->possible_hits.clear();
  for (size_t i = 0; i < ex->cls.size(); ++i)
    if (ex->cls[i] == PixelClass::kPossibleHit)
      ex->possible_hits.push_back(static_cast<uint32_t>(i));
}

}  // namespace ibrac
