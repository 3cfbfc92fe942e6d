// The built-in volume (builtin:volume): a procedural scene with structure at several scales,
// built in a fraction of a second on all cores, so that demos and tests need no data file.
//
// Inside a cube of 160^3 voxels: an outer spherical shell with a bumpy surface and round
// holes; gyroid sheets of varying thickness filling a ball inside it; a torus knot and four
// thin struts (tubes); and a cluster of smoothly merged blobs with denser, noise-shaped cores.
// Every feature has its own value, and the "builtin" transfer function shows each value as a
// colored iso-band (transfer_function.cpp), in this order of value: shell 0.25, gyroid 0.45,
// tubes 0.62, blob mantle 0.78, blob cores 0.95. Nested features have neighbouring values so
// that the ramp between them crosses no other band.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "volume/volume_io.h"
#include "volume/volume_renderer.h"
#include "volume/volume_scene.h"

namespace ibrac {

namespace {

constexpr float kShellValue = 0.25f, kGyroidValue = 0.45f, kTubeValue = 0.62f;
constexpr float kMantleValue = 0.78f, kCoreValue = 0.95f;

uint32_t hash3(int x, int y, int z) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^ static_cast<uint32_t>(y) * 0xd8163841u ^
               static_cast<uint32_t>(z) * 0xcb1ab31fu;
  h ^= h >> 15;
  h *= 0x2c1b3c6du;
  h ^= h >> 12;
  h *= 0x297a2d39u;
  h ^= h >> 15;
  return h;
}

float lattice(int x, int y, int z) {
  return static_cast<float>(hash3(x, y, z) >> 8) / 16777216.0f;
}

float fade(float t) {
  return t * t * t * (t * (t * 6 - 15) + 10);
}

// Value noise in [0, 1], smooth (C2) between lattice points.
float value_noise(float x, float y, float z) {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
  const float u = fade(x - fx), v = fade(y - fy), w = fade(z - fz);
  const auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float x00 = lerp(lattice(ix, iy, iz), lattice(ix + 1, iy, iz), u);
  const float x10 = lerp(lattice(ix, iy + 1, iz), lattice(ix + 1, iy + 1, iz), u);
  const float x01 = lerp(lattice(ix, iy, iz + 1), lattice(ix + 1, iy, iz + 1), u);
  const float x11 = lerp(lattice(ix, iy + 1, iz + 1), lattice(ix + 1, iy + 1, iz + 1), u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

// Three octaves, result in [0, 1].
float fbm(float x, float y, float z) {
  float sum = 0, amp = 0.5f, norm = 0;
  for (int o = 0; o < 3; ++o) {
    sum += amp * value_noise(x, y, z);
    norm += amp;
    x = x * 2.03f + 17.1f;
    y = y * 2.03f + 5.3f;
    z = z * 2.03f + 11.7f;
    amp *= 0.5f;
  }
  return sum / norm;
}

// 1 well inside (sd < -h), 0 well outside (sd > h), smooth across the surface sd = 0.
float inside(float sd, float h) {
  const float t = std::clamp((h - sd) / (2 * h), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

float smin(float a, float b, float k) {
  const float h = std::clamp(0.5f + 0.5f * (b - a) / k, 0.0f, 1.0f);
  return b + (a - b) * h - k * h * (1 - h);
}

struct Segment {
  Vec3 a, b;
  float radius;
};

// Signed distances to the tubes (knot and struts), by splatting each segment into the
// voxels near it: much cheaper than asking every voxel for its distance to every segment.
std::vector<float> tube_distances(int n, const std::vector<Segment>& segs, float far) {
  std::vector<float> sd(static_cast<size_t>(n) * n * n, far);
  const double vox = 2.0 / n;
  const auto coord = [&](int i) { return (i + 0.5) * vox - 1.0; };
  for (const Segment& s : segs) {
    const double reach = s.radius + 3 * vox;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      const double mn = std::min(s.a[a], s.b[a]) - reach, mx = std::max(s.a[a], s.b[a]) + reach;
      lo[a] = std::max(0, static_cast<int>(std::floor((mn + 1.0) / vox - 0.5)));
      hi[a] = std::min(n - 1, static_cast<int>(std::ceil((mx + 1.0) / vox - 0.5)));
    }
    const Vec3 ab = s.b - s.a;
    const double len2 = dot(ab, ab);
    for (int z = lo[2]; z <= hi[2]; ++z) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const Vec3 p(coord(x), coord(y), coord(z));
          const double t = len2 > 0 ? std::clamp(dot(p - s.a, ab) / len2, 0.0, 1.0) : 0.0;
          const float d = static_cast<float>(length(p - (s.a + ab * t))) - s.radius;
          float& cell = sd[(static_cast<size_t>(z) * n + y) * n + x];
          cell = std::min(cell, d);
        }
      }
    }
  }
  return sd;
}

std::vector<Segment> tube_segments() {
  std::vector<Segment> segs;
  // A (2, 3) torus knot, tilted so that no view sees it edge-on.
  constexpr int kSteps = 720;
  constexpr double kPi = 3.14159265358979323846;
  const double tilt = 0.5, ct = std::cos(tilt), st = std::sin(tilt);
  Vec3 prev;
  for (int i = 0; i <= kSteps; ++i) {
    const double s = 2 * kPi * i / kSteps;
    const double rr = 0.5 + 0.17 * std::cos(3 * s);
    const Vec3 p0(rr * std::cos(2 * s), rr * std::sin(2 * s), 0.17 * std::sin(3 * s));
    const Vec3 p(p0.x, ct * p0.y - st * p0.z, st * p0.y + ct * p0.z);
    if (i > 0) segs.push_back({prev, p, 0.03f});
    prev = p;
  }
  // Four thin struts from the blobs to the shell, under three voxels thick.
  const double k = 1.0 / std::sqrt(3.0);
  const Vec3 dirs[4] = {{k, k, k}, {-k, -k, k}, {-k, k, -k}, {k, -k, -k}};
  for (const Vec3& d : dirs) segs.push_back({d * 0.2, d * 0.84, 0.016f});
  return segs;
}

}  // namespace

VolumeData make_builtin_volume_data(int n) {
  VolumeData out;
  out.grid.dims[0] = out.grid.dims[1] = out.grid.dims[2] = n;
  out.grid.values.assign(static_cast<size_t>(n) * n * n, 0.0f);
  out.format = "builtin";
  out.sample_type = "float32";
  out.tf_hint = "builtin";
  const float vox = 2.0f / static_cast<float>(n);
  const float h = 0.8f * vox;  // half-width of every surface ramp: ~1.6 voxels in all
  const std::vector<float> tube_sd = tube_distances(n, tube_segments(), 1.0f);

  // Holes in the shell: unit directions and chord radii.
  struct Hole {
    Vec3 d;
    float r;
  };
  std::vector<Hole> holes;
  const double dirs[7][3] = {{0.2, 0.3, 1},   {-0.8, 0.5, 0.45}, {0.9, -0.2, 0.3},  {0, 1, -0.1},
                             {-0.3, -1, 0.2}, {0.4, 0.35, -1},   {-0.7, -0.3, -0.7}};
  const float radii[7] = {0.55f, 0.38f, 0.32f, 0.45f, 0.28f, 0.36f, 0.22f};
  for (int i = 0; i < 7; ++i) {
    holes.push_back({normalize(Vec3(dirs[i][0], dirs[i][1], dirs[i][2])), radii[i]});
  }
  struct Ball {
    float x, y, z, r;
  };
  const Ball blobs[4] = {{0.0f, 0.0f, 0.0f, 0.2f},
                         {0.24f, 0.14f, -0.1f, 0.12f},
                         {-0.17f, -0.2f, 0.14f, 0.13f},
                         {0.05f, -0.05f, 0.3f, 0.09f}};
  constexpr float kTwoPi = 6.28318530718f;
  const float gk = kTwoPi / 0.36f;  // gyroid period 0.36

  tbb::parallel_for(tbb::blocked_range<int>(0, n), [&](const tbb::blocked_range<int>& br) {
    for (int z = br.begin(); z != br.end(); ++z) {
      for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
          const float px = (x + 0.5f) * vox - 1, py = (y + 0.5f) * vox - 1,
                      pz = (z + 0.5f) * vox - 1;
          const float r = std::sqrt(px * px + py * py + pz * pz);
          float value = 0;
          // Shell: bumpy sphere, 0.06 thick, with holes.
          if (std::fabs(r - 0.86f) < 0.2f && r > 0) {
            const float radius = 0.82f + 0.08f * fbm(px * 3.5f + 3, py * 3.5f, pz * 3.5f);
            float sd = std::fabs(r - radius) - 0.03f;
            const Vec3 dir(px / r, py / r, pz / r);
            for (const Hole& ho : holes) {
              const float chord = static_cast<float>(length(dir - ho.d));
              sd = std::max(sd, (ho.r - chord) * r);
            }
            value = std::max(value, kShellValue * inside(sd, h));
          }
          // Gyroid sheets in a ball, thickness modulated by noise.
          if (r < 0.66f) {
            const float sx = std::sin(gk * px), cx = std::cos(gk * px);
            const float sy = std::sin(gk * py), cy = std::cos(gk * py);
            const float sz = std::sin(gk * pz), cz = std::cos(gk * pz);
            const float g = sx * cy + sy * cz + sz * cx;
            const float thick = 0.012f + 0.03f * fbm(px * 2.5f, py * 2.5f + 7, pz * 2.5f);
            float sd = std::max(std::fabs(g) / (gk * 1.1f) - thick, r - 0.62f);
            // Cut away the octant that faces the default camera, to show the blobs within.
            sd = std::max(sd, std::min(std::min(px, py), pz - 0.05f));
            value = std::max(value, kGyroidValue * inside(sd, h));
          }
          // Tubes.
          const size_t idx = (static_cast<size_t>(z) * n + y) * n + x;
          value = std::max(value, kTubeValue * inside(tube_sd[idx], h));
          // Blobs: smooth union of balls, and noisy cores at half their radius.
          if (r < 0.5f) {
            float mantle = 1e9f, core = 1e9f;
            for (const Ball& b : blobs) {
              const float d = std::sqrt((px - b.x) * (px - b.x) + (py - b.y) * (py - b.y) +
                                        (pz - b.z) * (pz - b.z));
              mantle = smin(mantle, d - b.r, 0.08f);
              core = std::min(core, d - 0.5f * b.r);
            }
            core += 0.05f * (fbm(px * 9 + 1, py * 9, pz * 9 + 3) - 0.5f);
            // Cores sit inside the mantle, so their ramp runs from the mantle's value up.
            value = std::max(value, kMantleValue * inside(mantle, h) +
                                        (kCoreValue - kMantleValue) * inside(core, h));
          }
          out.grid.values[idx] = std::clamp(value, 0.0f, 1.0f);
        }
      }
    }
  });
  return out;
}

StatusOr<std::shared_ptr<const ModelRenderer>> load_builtin_volume(const VolumeSettings& settings) {
  auto data = std::make_shared<const VolumeData>(make_builtin_volume_data(160));
  IBRAC_ASSIGN_OR_RETURN(TransferFunction tf, resolve_transfer_function(settings.transfer_function,
                                                                        data->grid, data->tf_hint));
  IBRAC_ASSIGN_OR_RETURN(std::shared_ptr<const VolumeRenderer> r,
                         VolumeRenderer::create(data, std::move(tf), settings));
  return std::shared_ptr<const ModelRenderer>(std::move(r));
}

std::shared_ptr<const ModelRenderer> make_builtin_volume(const VolumeSettings& settings) {
  StatusOr<std::shared_ptr<const ModelRenderer>> r = load_builtin_volume(settings);
  if (r.ok()) return std::move(r).value();
  // A bad --tf or a step out of range: the built-in scene then shows itself as designed.
  const VolumeSettings defaults;
  return std::move(load_builtin_volume(defaults)).value();
}

}  // namespace ibrac
