// The plain epipolar walk: docs/bitstream.md section 6 is the normative description; the step
// numbers below refer to it.
#include "decoder/epipolar_walk.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "decoder/parallel_rows.h"

namespace ibrac {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Homogeneous {
  double x, y, w;
};

// Narrows [lo, hi] to where a0 + t * a1 >= 0.
inline void clip_linear(double a0, double a1, double* lo, double* hi) {
  if (a1 > 0) {
    *lo = std::max(*lo, -a0 / a1);
  } else if (a1 < 0) {
    *hi = std::min(*hi, -a0 / a1);
  } else if (a0 < 0) {
    *lo = kInf;  // never satisfied
  }
}

inline int clamp_index(double v, int n) {
  const double f = std::floor(v);
  if (!(f >= 0)) return 0;
  if (f >= n - 1) return n - 1;
  return static_cast<int>(f);
}

inline bool depths_agree(double a, double b, double tolerance) {
  return std::fabs(a - b) <= tolerance * std::max(a, b);
}

// Section 6.6: bilinear interpolation of the reference color at (u, v) over the neighbours whose
// inverse depth agrees with the crossing's surface; nearest sample pixel when none does.
Rgb8 interpolate_color(const Reference& ref, double u, double v, double surface_inv,
                       double tolerance, int fallback_index) {
  const int w = ref.color.width, h = ref.color.height;
  const double fx = u - 0.5, fy = v - 0.5;
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const double ax = fx - x0f, ay = fy - y0f;
  const int x0 = static_cast<int>(x0f), y0 = static_cast<int>(y0f);
  double sum_r = 0, sum_g = 0, sum_b = 0, sum_w = 0;
  for (int j = 0; j < 2; ++j) {
    const int yy = y0 + j;
    if (yy < 0 || yy >= h) continue;
    const double wy = j ? ay : 1.0 - ay;
    for (int i = 0; i < 2; ++i) {
      const int xx = x0 + i;
      if (xx < 0 || xx >= w) continue;
      const double wx = i ? ax : 1.0 - ax;
      const size_t q = static_cast<size_t>(yy) * w + xx;
      if (!depths_agree(ref.inv_depth[q], surface_inv, tolerance)) continue;
      const double wt = wx * wy;
      const Rgb8 c = ref.color.pixels[q];
      sum_r += wt * c.r;
      sum_g += wt * c.g;
      sum_b += wt * c.b;
      sum_w += wt;
    }
  }
  if (!(sum_w > 0)) return ref.color.pixels[static_cast<size_t>(fallback_index)];
  auto to8 = [&](double s) {
    const double v8 = std::floor(s / sum_w + 0.5);
    return static_cast<uint8_t>(std::clamp(v8, 0.0, 255.0));
  };
  return {to8(sum_r), to8(sum_g), to8(sum_b)};
}

}  // namespace

WalkResult walk_pixel(const Reference& ref, const ReferenceProjection& proj, const WalkParams& p,
                      const Camera& camera, int x, int y) {
  WalkResult res;
  res.color = p.background;
  const int rw = ref.color.width, rh = ref.color.height;

  // 6.1: the new ray, clipped to the bounds.
  const Vec3 d = camera.pixel_ray(x, y);
  double t0, t1;
  if (!clip_ray_to_box(p.bounds, camera.position, d, 0.0, kInf, &t0, &t1)) return res;

  // 6.2: h(t) = h0 + t * h1 in the reference image; the part of [t0, t1] in front of the
  // reference camera and inside its image.
  const Vec3 c = camera.position - proj.position;
  const Homogeneous h0{dot(c, proj.row_x), dot(c, proj.row_y), dot(c, proj.row_w)};
  const Homogeneous h1{dot(d, proj.row_x), dot(d, proj.row_y), dot(d, proj.row_w)};
  const double w_min = 1e-9 * length(p.bounds.hi - p.bounds.lo);
  double ta = t0, tb = t1;
  clip_linear(h0.w - w_min, h1.w, &ta, &tb);
  clip_linear(h0.x, h1.x, &ta, &tb);
  clip_linear(rw * h0.w - h0.x, rw * h1.w - h1.x, &ta, &tb);
  clip_linear(h0.y, h1.y, &ta, &tb);
  clip_linear(rh * h0.w - h0.y, rh * h1.w - h1.y, &ta, &tb);
  if (!(ta <= tb) || ta > t0) {
    res.cls = PixelClass::kPossibleHit;
    res.reason = PossibleReason::kUnseenStart;
    return res;
  }

  // 6.3: the segment A -> B, inverse depth affine in the screen parameter s in [0, 1].
  const double wa = h0.w + ta * h1.w, wb = h0.w + tb * h1.w;
  const double ua = (h0.x + ta * h1.x) / wa, va = (h0.y + ta * h1.y) / wa;
  const double ub = (h0.x + tb * h1.x) / wb, vb = (h0.y + tb * h1.y) / wb;
  const double ra = 1.0 / wa, rb = 1.0 / wb;
  const double du = ub - ua, dv = vb - va;
  const bool x_major = std::fabs(du) >= std::fabs(dv);
  const double major_a = x_major ? ua : va, major_d = x_major ? du : dv;

  // 6.4: the walk. Samples: A, the pixel centers of the major axis strictly inside the
  // segment, B.
  double prev_s = 0.0, prev_r = ra;
  int prev_index = clamp_index(va, rh) * rw + clamp_index(ua, rw);
  double prev_inv = ref.inv_depth[static_cast<size_t>(prev_index)];
  if (prev_r < prev_inv) {
    res.cls = PixelClass::kPossibleHit;
    res.reason = PossibleReason::kBehindAtStart;
    return res;
  }
  const double step = major_d > 0 ? 1.0 : -1.0;
  double center = major_d > 0 ? std::floor(major_a + 0.5) + 0.5 : std::ceil(major_a - 0.5) - 0.5;
  const double major_b = major_a + major_d;
  while (true) {
    double s;
    bool last = false;
    if (major_d != 0 && (major_d > 0 ? center < major_b : center > major_b)) {
      s = (center - major_a) / major_d;
      center += step;
    } else {
      s = 1.0;
      last = true;
    }
    const double u = last ? ub : ua + s * du;
    const double v = last ? vb : va + s * dv;
    const double r = last ? rb : ra + s * (rb - ra);
    const int index = clamp_index(v, rh) * rw + clamp_index(u, rw);
    const double inv = ref.inv_depth[static_cast<size_t>(index)];
    if (r < inv) {
      // 6.5: a crossing between the previous sample and this one.
      const double front = prev_r - prev_inv;  // >= 0
      const double behind = r - inv;           // < 0
      const double alpha = front / (front - behind);
      const double sc = prev_s + alpha * (s - prev_s);
      const double uc = ua + sc * du, vc = va + sc * dv;
      const double surface_inv = prev_inv + alpha * (inv - prev_inv);
      const double lambda = sc * wa / (sc * wa + (1.0 - sc) * wb);
      res.has_estimate = true;
      res.depth = ta + lambda * (tb - ta);
      const int nearest = alpha < 0.5 ? prev_index : index;
      res.color = interpolate_color(ref, uc, vc, surface_inv, p.tolerance, nearest);
      if (depths_agree(prev_inv, inv, p.tolerance)) {
        res.cls = PixelClass::kDefiniteHit;
      } else {
        res.cls = PixelClass::kPossibleHit;
        res.reason = PossibleReason::kDepthJump;
      }
      return res;
    }
    if (last) break;
    prev_s = s;
    prev_r = r;
    prev_index = index;
    prev_inv = inv;
  }
  // 6.4, end: in front all the way.
  if (tb < t1) {
    res.cls = PixelClass::kPossibleHit;
    res.reason = PossibleReason::kLeftReference;
  }
  return res;
}

void extract(const Reference& ref, const WalkParams& params, const Camera& camera, int threads,
             Extraction* out) {
  const int w = camera.width, h = camera.height;
  const size_t n = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  out->cls.assign(n, PixelClass::kDefiniteMiss);
  out->reason.assign(n, PossibleReason::kNone);
  out->color = ColorImage(w, h, params.background);
  out->has_estimate.assign(n, 0);
  out->depth.assign(n, kInf);
  const ReferenceProjection proj(ref.camera);
  parallel_rows(h, threads, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        const WalkResult r = walk_pixel(ref, proj, params, camera, x, y);
        out->cls[i] = r.cls;
        out->reason[i] = r.reason;
        out->color.pixels[i] = r.color;
        out->has_estimate[i] = r.has_estimate ? 1 : 0;
        if (r.has_estimate) out->depth[i] = r.depth;
      }
    }
  });
  out->possible_hits.clear();
  for (size_t i = 0; i < n; ++i)
    if (out->cls[i] == PixelClass::kPossibleHit) out->possible_hits.push_back(static_cast<uint32_t>(i));
}

}  // namespace ibrac
