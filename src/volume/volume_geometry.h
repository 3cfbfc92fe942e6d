// What a loaded volume's voxels mean in the file's own terms, which the normalized grid
// (values in [0, 1], axes in index order) no longer says: a voxel's value in the file's units
// and its physical position. The slice view (volume_slice.h, docs/protocol.md "slice") reports
// both, so that a reading on the page is one a scientist can compare with other tools.
#pragma once

#include <cmath>
#include <string>

#include "base/vec3.h"

namespace ibrac {

// The loaders' normalization undone: stored sample = raw_lo + normalized * (raw_hi - raw_lo),
// then the file's own scaling (NIfTI's scl_slope and scl_inter; 1 and 0 for other formats).
struct FileValueMap {
  double raw_lo = 0, raw_hi = 1;  // the stored samples that normalize to 0 and to 1
  // The stored samples are integers: the sample is rounded before scaling, which makes the
  // value exact for integer data of up to 2^24 levels (the normalized float's precision).
  bool integer = false;
  double slope = 1, inter = 0;

  double value(double normalized) const {
    double raw = raw_lo + normalized * (raw_hi - raw_lo);
    if (integer) raw = std::round(raw);
    return slope * raw + inter;
  }
};

// Voxel index (i, j, k), i along the file's first axis, to a physical position:
// m * (i, j, k, 1). NIfTI: the sform when its code is set, else the qform, else the voxel
// sizes (the standard's method 1), in its RAS+ millimetres; NRRD: the space directions and
// origin in the header's space; other formats: the voxel spacing alone.
struct IndexToPhysical {
  double m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  // The physical space's name: "RAS" (NIfTI), NRRD's space ("LPS", "RAS", "scanner-xyz", ...);
  // empty when the file has none and the coordinates are index times spacing.
  std::string space;

  Vec3 apply(double i, double j, double k) const {
    return {m[0][0] * i + m[0][1] * j + m[0][2] * k + m[0][3],
            m[1][0] * i + m[1][1] * j + m[1][2] * k + m[1][3],
            m[2][0] * i + m[2][1] * j + m[2][2] * k + m[2][3]};
  }

  static IndexToPhysical diagonal(const Vec3& spacing) {
    IndexToPhysical t;
    for (int r = 0; r < 3; ++r) t.m[r][r] = spacing[r];
    return t;
  }
};

}  // namespace ibrac
