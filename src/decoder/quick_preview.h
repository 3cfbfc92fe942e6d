// The page's preview within a few milliseconds of the input (issue 10; not normative: the
// server's frame replaces it). R_I at full resolution costs tens of milliseconds a frame in
// WebAssembly, so the preview warps a reduced copy of the nearest held reference instead: each
// `scale` x `scale` block of the reference becomes one pixel (its nearest surface's depth code,
// the mean of its colours), R_I renders the new view at the reduced size, the holes are filled
// as in the full preview (fill_preview_holes), and the page scales the small image up (a
// canvas drawImage with smoothing). docs/results.md, "The browser's decode (issue 10, session
// 8)", measures what it costs and what it is worth.
#pragma once

#include <span>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "base/view_change.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"

namespace ibrac {

// `camera` for an image `scale` times smaller each way: the same pose, focal / scale, sizes
// rounded up.
Camera reduced_camera(const Camera& camera, int scale);

// *out becomes `ref` reduced `scale` times (scale >= 1): per block the largest depth code (the
// nearest surface; 0 when the block shows none) and the rounded mean of its colours; then
// inverse depths, translucency and the pyramid as finish_reference makes them.
void reduce_reference(const Reference& ref, int scale, const WalkParams& params, Reference* out);

// The index of the nearest of `cameras` to `camera` by view_change_degrees (null entries skipped;
// the earliest of equals); -1 when there is none.
int nearest_camera(std::span<const Camera* const> cameras, const Camera& camera,
                   const Vec3& center);

// The preview of full-size `camera` from a reduced reference: R_I for reduced_camera(camera,
// scale), then fill_preview_holes; *out has the reduced size. Returns kOk, or
// kInvalidArgument if the reduced camera's size is not `reduced`'s.
Status quick_preview(const Reference& reduced, int scale, const WalkParams& params,
                     const Camera& camera, ColorImage* out);

}  // namespace ibrac
