// R_I's rows in 4 lanes (SegmentKernel::kVec4 and kVec4Generic): the 4-lane set-up of
// segment_lanes.h, then the rest of 6.3 and 6.4's interior samples of four pixels in lockstep
// (walk_lanes.cpp says how). Internal to R_I: epipolar_walk.cpp's extract_with_kernel chooses
// these rows by the kernel.
#pragma once

#include "decoder/walk_fast.h"

namespace ibrac::walk_internal {

#if defined(__x86_64__) && defined(__GNUC__)
#define IBRAC_HAS_AVX2_WALK 1
// Rows [y0, y1) with the AVX2 build of the lanes (kVec4).
void fast_rows_avx2(const FastFrame& f, int y0, int y1);
#endif

// Rows [y0, y1) with the baseline build of the lanes (kVec4Generic; WebAssembly SIMD128's kernel).
void fast_rows_generic(const FastFrame& f, int y0, int y1);

}  // namespace ibrac::walk_internal
