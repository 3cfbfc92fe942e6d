// Depth quantization of reference images (bitstream.md, section 4.1).
//
// Reference depths travel as codes of `depth_bits` bits (sequence header): 0 is background,
// 1..2^bits - 1 are inverse view depth, linear between the farthest and nearest corner of the
// scene's bounds as seen by that frame's camera. Inverse depth is what the epipolar walk compares
// (it is affine along the line), so a uniform step in it is the right quantizer. Both sides compute
// the mapping from the camera and the header's bounds, and both use the quantized value, never the
// renderer's float.
#pragma once

#include <cmath>
#include <cstdint>

#include "base/camera.h"
#include "base/vec3.h"

namespace ibrac {

inline constexpr int kMinDepthBits = 8;
inline constexpr int kMaxDepthBits = 16;

struct DepthMapping {
  double inv_near = 1;  // code max_code
  double inv_far = 0;   // code 1
  uint32_t max_code = 65535;
};

inline DepthMapping depth_mapping_for(const Camera& camera, const Aabb& bounds, int depth_bits) {
  double zmin = 1e300, zmax = -1e300;
  for (int i = 0; i < 8; ++i) {
    const Vec3 corner{(i & 1) ? bounds.hi.x : bounds.lo.x, (i & 2) ? bounds.hi.y : bounds.lo.y,
                      (i & 4) ? bounds.hi.z : bounds.lo.z};
    const double z = dot(corner - camera.position, camera.forward);
    zmin = z < zmin ? z : zmin;
    zmax = z > zmax ? z : zmax;
  }
  // A camera inside the box sees surfaces arbitrarily close; 1/1000 of the box's size is as
  // near as the codes resolve.
  const double floor_z = 1e-3 * length(bounds.hi - bounds.lo);
  if (zmin < floor_z) zmin = floor_z;
  if (zmax < zmin * 1.001) zmax = zmin * 1.001;
  return {1.0 / zmin, 1.0 / zmax, (1u << depth_bits) - 1u};
}

// View depth (kBackgroundDepth or any non-finite or non-positive value: background) to a code.
inline uint16_t quantize_depth(const DepthMapping& m, double depth) {
  if (!(depth > 0) || !(depth < 1e300)) return 0;
  const double x = (1.0 / depth - m.inv_far) / (m.inv_near - m.inv_far) * (m.max_code - 1);
  const double r = std::floor(x + 0.5);
  if (!(r >= 0)) return 1;
  if (r >= m.max_code - 1) return static_cast<uint16_t>(m.max_code);
  return static_cast<uint16_t>(1 + static_cast<uint32_t>(r));
}

// Inverse view depth of a code; 0 for background (a ray is always in front of it).
inline double code_to_inv_depth(const DepthMapping& m, uint16_t code) {
  if (code == 0) return 0.0;
  return m.inv_far + (m.inv_near - m.inv_far) * (static_cast<double>(code - 1) / (m.max_code - 1));
}

}  // namespace ibrac
