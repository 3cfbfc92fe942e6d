// The per-pixel set-up of R_I (docs/bitstream.md 6.1-6.3: the ray's clip to the bounds and to the
// reference view, and the segment's end points) for a run of pixels of one row at once.
//
// At small camera steps this set-up, 17 divisions for a pixel that walks, costs more than the
// walk itself (docs/results.md, "R_I fast path"). Its arithmetic is the same for every pixel, so
// SIMD lanes can run several pixels side by side: each lane does exactly the IEEE binary64
// operations of the scalar set-up, in the same order (add, sub, mul, div are correctly rounded in
// SSE2, AVX2 and WebAssembly SIMD alike), and the scalar code's branches become selects whose
// conditions are its comparisons, written so that NaNs and signed zeros choose as they do there.
// The result is bit for bit the scalar one (section 9), whichever kernel ran: tested lane for lane
// against setup_segment (epipolar_walk_test.cpp), as dav1d's checkasm tests its assembly.
//
// The kernels use the compilers' vector extensions (GCC and Clang), no intrinsics header, so the
// decoder still builds with the standard library alone: 2 lanes map to SSE2 (x86-64's baseline)
// and to WebAssembly SIMD128 under -msimd128; 4 lanes to AVX2, compiled as a target clone and
// chosen at run time on x86-64, or, the same source compiled for the baseline (kVec4Generic), to
// pairs of SSE2 or SIMD128 operations.
#pragma once

#include <cstdint>
#include <vector>

#include "base/camera.h"
#include "base/vec3.h"

namespace ibrac {

// Pixels per call: small enough for the lanes' outputs to stay in L1, large enough that the call
// and the dispatch cost nothing per pixel.
inline constexpr int kLaneChunk = 64;

// Which code runs R_I's fast path (epipolar_walk.cpp's extract_with_kernel). The kernels differ
// in speed only: every one gives the plain walk's bits (epipolar_walk_test.cpp iterates them all).
enum class SegmentKernel : uint8_t {
  kScalar,  // no lanes: the scalar set-up and walk per pixel (WebAssembly built without SIMD)
  kVec2,    // the set-up in 2 lanes (SSE2, SIMD128, or plain scalar code), the scalar walk
  kVec4,    // R_I in 4 lanes (the set-up and the walk of walk_lanes.cpp's lanes::), compiled
            // for AVX2: x86-64 only, when the CPU has it
  // The same 4-lane source compiled without a target attribute: two SSE2 operations per vector
  // op on x86-64, two f64x2 ones in WebAssembly under -msimd128 (the browser's kernel). Natively
  // it is the twin that lets the kernel tests run, on x86-64, exactly the code the browser runs.
  kVec4Generic,
};
// Is the kernel usable on this machine and build?
bool segment_kernel_available(SegmentKernel k);
// The fastest available kernel.
SegmentKernel best_segment_kernel();

// What the set-up of every pixel of one frame shares, computed once per frame with the operations
// the scalar set-up does (the same values).
struct SegmentConstants {
  double slab_lo[3], slab_hi[3];  // bounds.lo - origin, bounds.hi - origin, per axis (6.1)
  bool outside[3];                // the origin is outside the slab of that axis
  Vec3 row_x, row_y, row_w;       // the reference's projection rows (6.2)
  double h0x, h0y, h0w;           // the camera center in the reference's homogeneous coordinates
  double near_a0, right_a0, bottom_a0;
  double width, height;  // the reference's, as doubles
};

// Each pixel's outcome of 6.1-6.2, and for kWalk the end points of its segment (6.3).
enum class LaneState : uint8_t { kMissesBounds = 0, kUnseenStart = 1, kWalk = 2 };

struct SegmentLanes {
  alignas(64) double t1[kLaneChunk], ta[kLaneChunk], tb[kLaneChunk];
  alignas(64) double wa[kLaneChunk], wb[kLaneChunk], ra[kLaneChunk], rb[kLaneChunk];
  alignas(64) double ua[kLaneChunk], va[kLaneChunk], ub[kLaneChunk], vb[kLaneChunk];
  alignas(64) double du[kLaneChunk], dv[kLaneChunk];
  alignas(64) int64_t state[kLaneChunk];  // a LaneState per lane, as wide as a lane's double
  LaneState state_of(int k) const { return static_cast<LaneState>(state[k]); }
};

// The rays of one chunk: d = (dx[i] + row.x, dy[i] + row.y, dz[i] + row.z), the per-column part
// (forward + right * a) and the per-row part (up * b) of Camera::pixel_ray. The arrays must be
// readable up to a multiple of 4 past `count` (padded); lanes past `count` are garbage.
void set_up_segments(SegmentKernel kernel, const SegmentConstants& c, const double* dx,
                     const double* dy, const double* dz, const Vec3& row, int count,
                     SegmentLanes* out);

}  // namespace ibrac
