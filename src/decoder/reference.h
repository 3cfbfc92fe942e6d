// Reference: an image that new frames are predicted from, as both sides hold it: the camera,
// the RGB8 color and the quantized depth codes (depth_mapping.h), plus the inverse depths the
// epipolar walk reads, derived from the codes.
#pragma once

#include <cstdint>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "decoder/depth_mapping.h"

namespace ibrac {

struct Reference {
  uint32_t frame_number = 0;
  Camera camera;
  ColorImage color;
  std::vector<uint16_t> depth_code;  // row-major, 0 = background
  std::vector<double> inv_depth;     // code_to_inv_depth of each code
};

// Fills inv_depth from depth_code with the mapping of the reference's camera and bounds.
inline void finish_reference(const Aabb& bounds, Reference* ref) {
  const DepthMapping m = depth_mapping_for(ref->camera, bounds);
  ref->inv_depth.resize(ref->depth_code.size());
  for (size_t i = 0; i < ref->depth_code.size(); ++i)
    ref->inv_depth[i] = code_to_inv_depth(m, ref->depth_code[i]);
}

}  // namespace ibrac
