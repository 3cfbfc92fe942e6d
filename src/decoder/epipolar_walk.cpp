// R_I's API (epipolar_walk.h): walk_pixel, the plain walk of one pixel with the reference's own
// view first (6.0); extract, which chooses the walk and the kernel of each frame's rows; and the
// set-ups the tests compare lane for lane. docs/bitstream.md section 6 is the normative
// description; the step numbers refer to it. The walks: walk_plain.h (the plain walk and the
// pieces every walk shares), walk_fast.h (the fast scalar walk), walk_lanes.cpp (in lanes).
#include "decoder/epipolar_walk.h"

#include <cstddef>

#include "base/check.h"
#include "decoder/parallel_rows.h"
#include "decoder/possible_hits.h"
#include "decoder/walk_fast.h"
#include "decoder/walk_lanes.h"
#include "decoder/walk_plain.h"

namespace ibrac {

using walk_internal::fast_rows;
using walk_internal::FastFrame;
#ifdef IBRAC_HAS_AVX2_WALK
using walk_internal::fast_rows_avx2;
#endif
using walk_internal::fast_rows_generic;
using walk_internal::FrameConstants;
using walk_internal::FrameRays;
using walk_internal::kInf;
using walk_internal::Segment;
using walk_internal::segment_constants;
using walk_internal::setup_segment;
using walk_internal::store;
using walk_internal::walk_samples;

namespace {

WalkResult walk(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                const FrameConstants& fc, const Camera& camera, int x, int y, Traversal traversal) {
  WalkResult res;
  // 6.0: the reference's own camera sees the reference.
  if (fc.same_camera) {
    const size_t i = static_cast<size_t>(y) * camera.width + x;
    res.color = ref.color.pixels[i];
    if (ref.depth_code[i] != 0 || ref.translucent[i]) {
      res.cls = PixelClass::kDefiniteHit;
      res.has_estimate = true;
      res.depth = ref.inv_depth[i] > 0 ? 1.0 / ref.inv_depth[i] : kInf;
    }
    return res;
  }
  Segment g;
  if (!setup_segment<false>(ref, proj, p, fc, camera.pixel_ray(x, y), &g, &res)) return res;
  walk_samples(ref, p, g, traversal, &res);
  return res;
}

}  // namespace

WalkResult walk_pixel(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                      const Camera& camera, int x, int y, Traversal traversal) {
  return walk(ref, proj, p, FrameConstants(ref, proj, p, camera), camera, x, y, traversal);
}

LaneState plain_segment_setup(const Reference& ref, const WalkParams& p, const Camera& camera,
                              int x, int y, SegmentLanes* out, int k) {
  const ReferenceProjection proj(ref.camera);
  const FrameConstants fc(ref, proj, p, camera);
  Segment g;
  WalkResult res;
  if (!setup_segment<false>(ref, proj, p, fc, camera.pixel_ray(x, y), &g, &res))
    return res.cls == PixelClass::kDefiniteMiss ? LaneState::kMissesBounds
                                                : LaneState::kUnseenStart;
  out->t1[k] = g.t1;
  out->ta[k] = g.ta;
  out->tb[k] = g.tb;
  out->wa[k] = g.wa;
  out->wb[k] = g.wb;
  out->ra[k] = g.ra;
  out->rb[k] = g.rb;
  out->ua[k] = g.ua;
  out->va[k] = g.va;
  out->ub[k] = g.ub;
  out->vb[k] = g.vb;
  out->du[k] = g.du;
  out->dv[k] = g.dv;
  return LaneState::kWalk;
}

void lane_segment_setup(SegmentKernel kernel, const Reference& ref, const WalkParams& p,
                        const Camera& camera, int x0, int y, int count, SegmentLanes* out) {
  const ReferenceProjection proj(ref.camera);
  const FrameConstants fc(ref, proj, p, camera);
  const FrameRays rays(camera);
  IBRAC_CHECK(count >= 0 && count <= kLaneChunk && x0 >= 0 && x0 + count <= camera.width);
  // From any x0: copies, padded as the kernels need.
  double dx[kLaneChunk + 4] = {}, dy[kLaneChunk + 4] = {}, dz[kLaneChunk + 4] = {};
  for (int k = 0; k < count; ++k) {
    dx[k] = rays.cx[static_cast<size_t>(x0 + k)];
    dy[k] = rays.cy[static_cast<size_t>(x0 + k)];
    dz[k] = rays.cz[static_cast<size_t>(x0 + k)];
  }
  set_up_segments(kernel, segment_constants(ref, proj, p, fc), dx, dy, dz,
                  rays.row[static_cast<size_t>(y)], count, out);
}

void extract(const Reference& ref, const WalkParams& params, const Camera& camera,
             const RowRunner& rows, Extraction* out, Traversal traversal) {
  extract_with_kernel(best_segment_kernel(), ref, params, camera, rows, out, traversal);
}

void extract_with_kernel(SegmentKernel kernel, const Reference& ref, const WalkParams& params,
                         const Camera& camera, const RowRunner& rows, Extraction* out,
                         Traversal traversal) {
  const int w = camera.width, h = camera.height;
  const size_t n = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  // Sized, not filled: every path below stores every pixel (store()), so an Extraction reused
  // frame after frame keeps its storage and is written once a frame, not twice.
  out->cls.resize(n);
  out->reason.resize(n);
  out->color.width = w;
  out->color.height = h;
  out->color.pixels.resize(n);
  out->has_estimate.resize(n);
  out->depth.resize(n);
  const ReferenceProjection proj(ref.camera);
  const FrameConstants fc(ref, proj, params, camera);
  // kHierarchical takes the fast path (same results; tested against the plain walk) unless the
  // frame is the reference's own view (6.0).
  const bool fast = traversal == Traversal::kHierarchical && !fc.same_camera;
  // The list of possible hits is gathered by the rows' own calls (rebuild_possible_hits' list).
  PossibleHitBands hits(h);
  if (!fast) {
    parallel_rows(h, rows, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < w; ++x)
          store(walk(ref, proj, params, fc, camera, x, y, traversal),
                static_cast<size_t>(y) * w + x, out);
      hits.collect(out->cls.data(), w, y0, y1);
    });
  } else {
    const FrameRays rays(camera);
    const SegmentConstants sc = segment_constants(ref, proj, params, fc);
    const FastFrame f{ref, params, proj, fc, rays, sc, kernel, out};
    const auto classify = [&](int y0, int y1) {
#ifdef IBRAC_HAS_AVX2_WALK
      if (kernel == SegmentKernel::kVec4) return fast_rows_avx2(f, y0, y1);
#endif
      if (kernel == SegmentKernel::kVec4Generic) return fast_rows_generic(f, y0, y1);
#ifdef __wasm__
      // WebAssembly has a floor instruction (f64.floor): std::floor is one, no libm call.
      fast_rows<false>(f, y0, y1);
#else
      fast_rows<true>(f, y0, y1);
#endif
    };
    parallel_rows(h, rows, [&](int y0, int y1) {
      classify(y0, y1);
      hits.collect(out->cls.data(), w, y0, y1);
    });
  }
  hits.gather(&out->possible_hits);
}

}  // namespace ibrac
