#include "volume/volume_renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numbers>
#include <vector>

#include "base/hash.h"
#include "render/model_renderer.h"
#include "volume/transfer_function.h"
#include "volume/volume_io.h"
#include "volume/volume_scene.h"

namespace ibrac {
namespace {

std::shared_ptr<const VolumeData> constant_volume(int n, float value) {
  auto d = std::make_shared<VolumeData>();
  d->grid.dims[0] = d->grid.dims[1] = d->grid.dims[2] = n;
  d->grid.values.assign(static_cast<size_t>(n) * n * n, value);
  d->format = "memory";
  d->sample_type = "float32";
  return d;
}

TransferFunction constant_tf(double a) {
  return TransferFunction::from_points("const", {{0.0, 1, 1, 1, a}}).value();
}

VolumeSettings plain_settings(double step) {
  VolumeSettings s;
  s.step_voxels = step;
  s.shading = false;
  s.termination_opacity = 1.0;
  s.empty_space_skipping = true;
  return s;
}

// One pixel looking down -z through the center of the box [-1, 1]^3 from z = 5.
Camera axis_camera() {
  Camera c;
  c.width = 1;
  c.height = 1;
  c.position = Vec3(0, 0, 5);
  c.forward = Vec3(0, 0, -1);
  c.right = Vec3(1, 0, 0);
  c.up = Vec3(0, 1, 0);
  c.focal = 1;
  return c;
}

Camera orbit_camera(const Aabb& box, int size, double azimuth) {
  const double r = box.radius();
  const Vec3 eye = box.center() + Vec3(std::sin(azimuth) * 2.2, 0.5, std::cos(azimuth) * 2.2) * r;
  return look_at(eye, box.center(), Vec3(0, 1, 0), 0.5 * size / std::tan(0.35), size, size);
}

bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(VolumeRenderer, ConstantSlabFollowsBeerLambert) {
  for (const double step : {1.0, 0.5, 0.3}) {
    const double a0 = 0.02;
    auto r =
        VolumeRenderer::create(constant_volume(16, 0.5f), constant_tf(a0), plain_settings(step))
            .value();
    const Camera cam = axis_camera();
    const VolumeTrace t = r->trace(cam, 0, 0);
    // Samples at k * dt inside [4, 6]; each one is a segment of one step.
    const double dt = r->step_world();
    int n = 0;
    for (int64_t k = 0; k * dt <= 6.0; ++k) n += (k * dt >= 4.0) ? 1 : 0;
    const double exact = 1 - std::pow(1 - a0, n * dt / kTfReferenceLength);
    EXPECT_NEAR(t.alpha, exact, 2e-5) << "step " << step;
    // The continuous law over the slab's thickness L = 2, within one step's worth.
    const double sigma = -std::log(1 - a0) / kTfReferenceLength;
    const double continuous = 1 - std::exp(-sigma * 2.0);
    EXPECT_NEAR(t.alpha, continuous, sigma * dt * (1 - continuous) + 1e-6) << "step " << step;
    // White medium over the renderer's background.
    const RenderSample s = r->render_pixel(cam, 0, 0);
    const double bg = kVolumeBackground.r / 255.0;
    EXPECT_NEAR(s.color.r, 255.0 * (exact + (1 - exact) * bg), 0.51);
  }
}

TEST(VolumeRenderer, DepthIsWhereOpacityCrossesTheLevel) {
  const double a0 = 0.05;
  const double sigma = -std::log(1 - a0) / kTfReferenceLength;  // extinction per world unit
  for (const double level : {0.5, 0.3})
    for (const double step : {1.0, 0.5}) {
      VolumeSettings vs = plain_settings(step);
      vs.depth_opacity = level;
      auto r = VolumeRenderer::create(constant_volume(32, 0.5f), constant_tf(a0), vs).value();
      const Camera cam = axis_camera();
      const VolumeTrace t = r->trace(cam, 0, 0);
      const double expected = 4.0 - std::log(1.0 - level) / sigma;
      EXPECT_NEAR(t.depth, expected, r->step_world()) << "step " << step;

      // An oblique ray: the view depth advances by 1/|d| per unit of path.
      Camera wide = look_at(Vec3(0, 0, 5), Vec3(0, 0, 0), Vec3(0, 1, 0), 64, 64, 64);
      const int x = 40, y = 26;
      const Vec3 d = wide.pixel_ray(x, y);
      const double oblique = 4.0 - std::log(1.0 - level) / (sigma * length(d));
      const VolumeTrace to = r->trace(wide, x, y);
      EXPECT_NEAR(to.depth, oblique, r->step_world());
      EXPECT_EQ(r->render_pixel(wide, x, y).depth, to.depth);
    }
}

TEST(VolumeRenderer, TransparentRaysAndMissesShowTheBackground) {
  auto r = VolumeRenderer::create(constant_volume(8, 0.0f),
                                  TransferFunction::preset("grayscale").value(), VolumeSettings{})
               .value();
  Camera cam = axis_camera();
  RenderSample s = r->render_pixel(cam, 0, 0);
  EXPECT_EQ(s.color, r->background());
  EXPECT_EQ(s.depth, kBackgroundDepth);
  cam.position = Vec3(5, 0, 5);  // looking past the box
  s = r->render_pixel(cam, 0, 0);
  EXPECT_EQ(s.color, r->background());
  EXPECT_EQ(s.depth, kBackgroundDepth);
}

TEST(VolumeRenderer, AbsurdCamerasSeeBackground) {
  auto r =
      VolumeRenderer::create(constant_volume(8, 0.5f), constant_tf(0.1), VolumeSettings{}).value();
  Camera cam = axis_camera();
  cam.position = Vec3(std::nan(""), 0, 5);
  EXPECT_EQ(r->render_pixel(cam, 0, 0).depth, kBackgroundDepth);
  cam = axis_camera();
  cam.focal = 0;  // rays of infinite direction
  EXPECT_EQ(r->render_pixel(cam, 0, 0).depth, kBackgroundDepth);
  cam = axis_camera();
  cam.position = Vec3(0, 0, 1e200);
  EXPECT_EQ(r->render_pixel(cam, 0, 0).depth, kBackgroundDepth);
  cam.position = Vec3(0, 0, 5);
  EXPECT_NE(r->render_pixel(cam, 0, 0).depth, kBackgroundDepth);
}

TEST(VolumeRenderer, EarlyRayTerminationStopsJustPastTheLevel) {
  VolumeSettings s = plain_settings(0.5);
  s.termination_opacity = 0.9;
  auto r = VolumeRenderer::create(constant_volume(16, 0.5f), constant_tf(0.05), s).value();
  const VolumeTrace t = r->trace(axis_camera(), 0, 0);
  const double per_sample = 1 - std::pow(0.95, r->step_world() / kTfReferenceLength);
  EXPECT_GE(t.alpha, 0.9f);
  EXPECT_LT(t.alpha, 0.9 + per_sample);
}

TEST(VolumeRenderer, BoundsAreTheScaledCenteredBox) {
  VolumeGrid g;
  g.dims[0] = 10;
  g.dims[1] = 20;
  g.dims[2] = 40;
  g.spacing = Vec3(2, 1, 1);
  g.values.assign(10 * 20 * 40, 0.25f);
  VolumeSettings rs;
  auto r = make_volume_renderer(g, rs).value();
  const Aabb b = r->bounds();
  EXPECT_EQ(b.lo, Vec3(-0.5, -0.5, -1));
  EXPECT_EQ(b.hi, Vec3(0.5, 0.5, 1));
  EXPECT_NE(r->describe().find("10x20x40"), std::string::npos);
}

TEST(VolumeRenderer, OrientationMapsVolumeAxesToWorldAxes) {
  // Dense where volume x is small; world +x shows volume x mirrored, so the dense half is at +x.
  auto d = std::make_shared<VolumeData>();
  const int n = 16;
  d->grid.dims[0] = d->grid.dims[1] = d->grid.dims[2] = n;
  d->grid.values.resize(n * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) d->grid.values[(z * n + y) * n + x] = x < n / 2 ? 1.0f : 0.0f;
  d->orientation.flip[0] = true;
  auto tf = TransferFunction::from_points("step", {{0.0, 1, 1, 1, 0}, {0.5, 1, 1, 1, 0.3}}).value();
  auto r = VolumeRenderer::create(d, tf, plain_settings(0.5)).value();
  Camera cam = axis_camera();
  cam.position = Vec3(0.5, 0, 5);
  const float right = r->trace(cam, 0, 0).alpha;
  cam.position = Vec3(-0.5, 0, 5);
  const float left = r->trace(cam, 0, 0).alpha;
  EXPECT_GT(right, 0.99f);
  EXPECT_LT(left, 0.01f);
}

// A 48^3 ball: 1 inside radius 0.7 of the unit box, 0 outside radius 0.8, a ramp between
// (values cross 0.5 at radius 0.75).
std::shared_ptr<VolumeData> ball_volume() {
  auto d = std::make_shared<VolumeData>();
  const int n = 48;
  d->grid.dims[0] = d->grid.dims[1] = d->grid.dims[2] = n;
  d->grid.values.resize(n * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double px = (x + 0.5) / n * 2 - 1, py = (y + 0.5) / n * 2 - 1,
                     pz = (z + 0.5) / n * 2 - 1;
        const double r = std::sqrt(px * px + py * py + pz * pz);
        d->grid.values[(z * n + y) * n + x] =
            static_cast<float>(std::clamp((0.8 - r) * 10, 0.0, 1.0));
      }
  return d;
}

TEST(VolumeRenderer, ShadingLightsTheUpperLeftOfASphere) {
  auto d = ball_volume();
  auto tf =
      TransferFunction::from_points("surface", {{0.0, 1, 1, 1, 0}, {0.5, 1, 1, 1, 1}}).value();
  VolumeSettings s;
  s.shading = true;
  auto r = VolumeRenderer::create(d, tf, s).value();
  const Camera cam = look_at(Vec3(0, 0, 4), Vec3(0, 0, 0), Vec3(0, 1, 0), 150, 64, 64);
  const int upper_left = r->render_pixel(cam, 20, 20).color.g;
  const int lower_right = r->render_pixel(cam, 44, 44).color.g;
  EXPECT_GT(upper_left, lower_right + 40);
}

TEST(VolumeRenderer, PixelListMatchesFullFrameBitForBit) {
  VolumeSettings rs;
  rs.step_voxels = 1.0;
  auto r = make_builtin_volume(rs);
  const Camera cam = orbit_camera(r->bounds(), 64, 0.7);
  ColorImage color;
  DepthImage depth;
  render_frame(*r, cam, &color, &depth);
  std::vector<uint32_t> indices;
  for (uint32_t i = 0; i < 64 * 64; i += 7) indices.push_back((i * 2654435761u) % (64 * 64));
  indices.push_back(indices.front());  // a repeat
  std::vector<RenderSample> out(indices.size());
  render_pixels(*r, cam, indices, out);
  int shown = 0;
  for (size_t i = 0; i < indices.size(); ++i) {
    EXPECT_EQ(out[i].color, color[indices[i]]) << "pixel " << indices[i];
    EXPECT_TRUE(same_bits(out[i].depth, depth[indices[i]])) << "pixel " << indices[i];
    shown += out[i].depth != kBackgroundDepth;
  }
  EXPECT_GT(shown, 50);  // the view really shows the volume
}

// Renders every pixel with skipping on and off; both traces must agree in every bit.
void expect_skipping_exact(std::shared_ptr<const VolumeData> data, const TransferFunction& tf,
                           double step, const Camera& cam, bool expect_savings = true) {
  VolumeSettings on;
  on.step_voxels = step;
  VolumeSettings off = on;
  off.empty_space_skipping = false;
  auto a = VolumeRenderer::create(data, tf, on).value();
  auto b = VolumeRenderer::create(data, tf, off).value();
  ASSERT_GT(a->empty_cell_fraction(), 0.1);
  int64_t samples_on = 0, samples_off = 0, differing = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const VolumeTrace ta = a->trace(cam, x, y), tb = b->trace(cam, x, y);
      samples_on += ta.samples;
      samples_off += tb.samples;
      differing += !(same_bits(ta.r, tb.r) && same_bits(ta.g, tb.g) && same_bits(ta.b, tb.b) &&
                     same_bits(ta.alpha, tb.alpha) && same_bits(ta.depth, tb.depth));
    }
  }
  EXPECT_EQ(differing, 0) << "step " << step;
  if (expect_savings) {
    EXPECT_LT(samples_on, samples_off * 0.8) << "step " << step;
  }
}

TEST(VolumeRenderer, SkippingChangesNothing) {
  auto data = std::make_shared<const VolumeData>(make_builtin_volume_data(96));
  const TransferFunction tf = TransferFunction::preset("builtin").value();
  VolumeSettings probe;
  auto r = VolumeRenderer::create(data, tf, probe).value();
  for (const double step : {1.0, 0.5, 0.37}) {
    expect_skipping_exact(data, tf, step, orbit_camera(r->bounds(), 48, 0.3 + step));
  }
  // From inside the volume too (rays start at the camera; little there is empty).
  const Camera inside = look_at(Vec3(0.1, 0.2, 0.5), Vec3(0, 0, 0), Vec3(0, 1, 0), 20, 40, 40);
  expect_skipping_exact(data, tf, 0.5, inside, false);
}

// An empty cell is left in one jump, whichever way the ray runs along each axis: on a grid the
// transfer function makes wholly transparent, a ray looks up each cell it crosses (at most
// 3 * cells - 2 of them) once (the jump lands on the first sample past the exit), never once per
// sample: a wrong exit face would give the same pixels, one sample at a time, and a landing on
// the last sample before the exit (session 12's) looks most cells up twice.
TEST(VolumeRenderer, EmptyCellsAreLeftInOneLookUp) {
  auto d = std::make_shared<VolumeData>();
  const int n = 48;
  d->grid.dims[0] = d->grid.dims[1] = d->grid.dims[2] = n;
  d->grid.values.assign(static_cast<size_t>(n) * n * n, 0.0f);
  const TransferFunction tf = TransferFunction::preset("builtin").value();
  auto r = VolumeRenderer::create(d, tf, VolumeSettings{}).value();
  ASSERT_EQ(r->empty_cell_fraction(), 1.0);
  const int cells = r->macro_cells(0), most = 3 * cells - 1;  // one cell of slack
  int rays = 0, stepped = 0, worst = 0;
  // From every side and from above and below: each axis crossed both ways.
  const Vec3 eyes[] = {{2.5, 1.9, 2.2}, {-2.5, 1.9, 2.2}, {2.5, -1.9, -2.2}, {-2.5, -1.9, -2.2}};
  for (const Vec3& eye : eyes) {
    const Camera cam = look_at(eye, Vec3(0, 0, 0), Vec3(0, 1, 0), 30, 16, 16);
    for (const auto kernel :
         {VolumeRenderer::MarchKernel::kScalar, VolumeRenderer::MarchKernel::kLanes}) {
      for (int y = 0; y < cam.height; ++y) {
        for (int x = 0; x < cam.width; ++x) {
          const VolumeTrace t = r->trace_with(kernel, cam, x, y);
          rays += t.cell_lookups > 0;
          stepped += t.cell_lookups > most;
          worst = std::max(worst, t.cell_lookups);
          EXPECT_EQ(t.alpha, 0.0f);
        }
      }
    }
  }
  EXPECT_GT(rays, 1000);  // the views really cross the grid
  EXPECT_EQ(stepped, 0) << "at most " << most << " look-ups a ray, one made " << worst;
}

// The march reads each sample's axes once and shares them with the gradient's six neighbours:
// the same floats and doubles as the plain sample() and gradient(), inside the volume, on its
// edges (clamped reads) and outside it, on a cube and on a grid with a one-voxel axis.
TEST(VolumeRenderer, SharedReadsMatchThePlainReads) {
  auto flat = std::make_shared<VolumeData>();
  flat->grid.dims[0] = 9;
  flat->grid.dims[1] = 1;
  flat->grid.dims[2] = 5;
  flat->grid.values.resize(45);
  for (size_t i = 0; i < flat->grid.values.size(); ++i)
    flat->grid.values[i] = static_cast<float>((i * 37) % 11) / 10.0f;
  const TransferFunction tf = TransferFunction::preset("builtin").value();
  for (std::shared_ptr<const VolumeData> data :
       {std::make_shared<const VolumeData>(make_builtin_volume_data(24)),
        std::shared_ptr<const VolumeData>(flat)}) {
    auto r = VolumeRenderer::create(data, tf, VolumeSettings{}).value();
    uint32_t h = 99;
    int disagree = 0;
    for (int i = 0; i < 20000; ++i) {
      double u[3];
      for (int a = 0; a < 3; ++a) {
        h = h * 1664525u + 1013904223u;
        // From two voxels before the grid to two past it.
        u[a] = -2.0 + (data->grid.dims[a] + 4.0) * ((h >> 8) / 16777216.0);
      }
      disagree += !r->shared_reads_agree(u[0], u[1], u[2]);
    }
    // Exactly on voxel centers and cell corners too.
    for (int z = -1; z <= data->grid.dims[2]; ++z)
      for (int x = -1; x <= data->grid.dims[0]; ++x) {
        disagree += !r->shared_reads_agree(x + 0.5, 0.5, z + 0.5);
        disagree += !r->shared_reads_agree(x, 0.0, z);
      }
    EXPECT_EQ(disagree, 0);
  }
}

// Every pixel of `cam` through each march kernel this CPU runs against the scalar march (the
// oracle): the traces that differ in any bit. `shown` counts the pixels with a depth.
int lane_march_mismatches(const VolumeRenderer& r, const Camera& cam, int* shown) {
  using K = VolumeRenderer::MarchKernel;
  int differing = 0;
  for (const K k : {K::kLanes, K::kLanesAvx2}) {
    if (!r.march_kernel_available(k)) continue;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const VolumeTrace a = r.trace_with(K::kScalar, cam, x, y), b = r.trace_with(k, cam, x, y);
        differing += !(same_bits(a.r, b.r) && same_bits(a.g, b.g) && same_bits(a.b, b.b) &&
                       same_bits(a.alpha, b.alpha) && same_bits(a.depth, b.depth) &&
                       a.samples == b.samples && a.cell_lookups == b.cell_lookups);
        if (k == K::kLanes) *shown += a.depth != kBackgroundDepth;
      }
    }
  }
  return differing;
}

std::shared_ptr<const VolumeRenderer> as_volume(std::shared_ptr<const ModelRenderer> r) {
  return std::dynamic_pointer_cast<const VolumeRenderer>(std::move(r));
}

// The SIMD lanes (volume/march_lanes.h) give the scalar march's bits: the built-in volume and
// brainsmall.den (if this checkout has data/) from several sides, close up and from inside,
// shaded and not, clipped, with a gradient ramp, and grids with a one-voxel axis (x or y), where
// the lanes read a row's two voxels from one.
TEST(VolumeRenderer, LaneMarchMatchesTheScalarMarch) {
  auto builtin = as_volume(make_builtin_volume(VolumeSettings{}));
  ASSERT_NE(builtin, nullptr);
  if (builtin->march_kernel_available(VolumeRenderer::MarchKernel::kLanesAvx2)) {
    EXPECT_EQ(builtin->march_kernel(), VolumeRenderer::MarchKernel::kLanesAvx2);
  }
  int shown = 0;
  for (const double azimuth : {0.3, 2.1, 4.0})
    EXPECT_EQ(lane_march_mismatches(*builtin, orbit_camera(builtin->bounds(), 40, azimuth), &shown),
              0)
        << "azimuth " << azimuth;
  const Camera close = look_at(Vec3(0.4, 0.3, 1.6), Vec3(0, 0, 0), Vec3(0, 1, 0), 60, 32, 32);
  const Camera inside = look_at(Vec3(0.1, 0.2, 0.5), Vec3(0, 0, 0), Vec3(0, 1, 0), 20, 32, 32);
  EXPECT_EQ(lane_march_mismatches(*builtin, close, &shown), 0);
  EXPECT_EQ(lane_march_mismatches(*builtin, inside, &shown), 0);
  EXPECT_GT(shown, 2000);  // the views really show the volume

  VolumeSettings unshaded;
  unshaded.shading = false;
  unshaded.step_voxels = 0.37;
  unshaded.clip.box = true;
  unshaded.clip.box_lo = Vec3(0.1, 0.2, 0.0);
  unshaded.clip.box_hi = Vec3(0.8, 1.0, 0.6);
  auto clipped = as_volume(make_builtin_volume(unshaded));
  EXPECT_EQ(lane_march_mismatches(*clipped, orbit_camera(clipped->bounds(), 32, 1.2), &shown), 0);
  TransferFunction ramp = builtin->transfer_function();
  ASSERT_TRUE(ramp.set_gradient_ramp(0.01, 0.2).ok());
  auto ramped = builtin->with_transfer_function(ramp).value();
  EXPECT_EQ(lane_march_mismatches(*ramped, orbit_camera(ramped->bounds(), 32, 5.0), &shown), 0);

  const TransferFunction tf = TransferFunction::preset("builtin").value();
  for (const int flat_axis : {0, 1}) {
    auto d = std::make_shared<VolumeData>();
    d->grid.dims[0] = flat_axis == 0 ? 1 : 9;
    d->grid.dims[1] = flat_axis == 1 ? 1 : 7;
    d->grid.dims[2] = 6;
    d->grid.values.resize(static_cast<size_t>(d->grid.dims[0]) * d->grid.dims[1] * 6);
    for (size_t i = 0; i < d->grid.values.size(); ++i)
      d->grid.values[i] = static_cast<float>((i * 37) % 11) / 10.0f;
    auto r = VolumeRenderer::create(d, tf, VolumeSettings{}).value();
    EXPECT_EQ(lane_march_mismatches(*r, orbit_camera(r->bounds(), 24, 0.8), &shown), 0)
        << "one voxel on axis " << flat_axis;
  }

  const std::string brain = std::string(IBRAC_TEST_DATA_DIR) + "/brainsmall.den";
  if (!std::filesystem::exists(brain)) GTEST_SKIP() << "no " << brain << " (make get-data)";
  auto bs = as_volume(load_volume_scene(brain, RawVolumeOptions{}, VolumeSettings{}).value());
  ASSERT_NE(bs, nullptr);
  const int before = shown;
  for (const double azimuth : {0.0, 1.9, 3.5})
    EXPECT_EQ(lane_march_mismatches(*bs, orbit_camera(bs->bounds(), 48, azimuth), &shown), 0)
        << "brainsmall.den, azimuth " << azimuth;
  EXPECT_GT(shown - before, 1000);
}

// The lanes march's four-sample batch and its cell walk against their plain twins (the scalar
// reads and walk) on random rays: clamped edges, axes the ray does not move along, every cell.
TEST(VolumeRenderer, BatchAndCellWalkMatchTheirPlainTwins) {
  std::vector<std::shared_ptr<const VolumeRenderer>> renderers;
  renderers.push_back(as_volume(make_builtin_volume(VolumeSettings{})));
  const TransferFunction tf = TransferFunction::preset("builtin").value();
  for (const int flat_axis : {0, 1}) {
    auto d = std::make_shared<VolumeData>();
    d->grid.dims[0] = flat_axis == 0 ? 1 : 19;
    d->grid.dims[1] = flat_axis == 1 ? 1 : 17;
    d->grid.dims[2] = 11;
    d->grid.values.resize(static_cast<size_t>(d->grid.dims[0]) * d->grid.dims[1] * 11);
    for (size_t i = 0; i < d->grid.values.size(); ++i)
      d->grid.values[i] = static_cast<float>((i * 37) % 11) / 10.0f;
    renderers.push_back(VolumeRenderer::create(d, tf, VolumeSettings{}).value());
  }
  uint32_t h = 2024;
  const auto next = [&h] {
    h = h * 1664525u + 1013904223u;
    return (h >> 8) / 16777216.0;  // [0, 1)
  };
  for (const auto& r : renderers) {
    ASSERT_NE(r, nullptr);
    const VolumeGrid& g = r->data().grid;
    int batch_disagree = 0, walk_disagree = 0;
    for (int i = 0; i < 4000; ++i) {
      double ou[3], du[3];
      for (int a = 0; a < 3; ++a) {
        ou[a] = -6.0 + (g.dims[a] + 12.0) * next();
        du[a] = next() < 0.2 ? 0.0 : -2.0 + 4.0 * next();
      }
      const double dt = 0.05 + 0.6 * next();
      const int64_t k0 = static_cast<int64_t>(next() * 300.0) - 20;
      batch_disagree += !r->batch_reads_agree(ou, du, k0, dt);
      int c[3];
      for (int a = 0; a < 3; ++a) {
        const int n = r->macro_cells(a);
        const double p = next();
        c[a] = p < 0.15 ? 0 : p > 0.85 ? n - 1 : std::min(n - 1, static_cast<int>(p * n));
      }
      walk_disagree += !r->cell_walk_agrees(ou, du, c[0], c[1], c[2]);
    }
    EXPECT_EQ(batch_disagree, 0) << r->describe();
    EXPECT_EQ(walk_disagree, 0) << r->describe();
  }
}

TEST(VolumeRenderer, SkippingChangesNothingOnNoise) {
  // Many small islands of non-zero opacity: the hardest case for the cell walk.
  auto d = std::make_shared<VolumeData>();
  const int n = 40;
  d->grid.dims[0] = d->grid.dims[1] = d->grid.dims[2] = n;
  d->grid.values.resize(n * n * n);
  uint32_t h = 12345;
  for (float& v : d->grid.values) {
    h = h * 1664525u + 1013904223u;
    v = (h >> 8) / 16777216.0f < 0.0003f ? 1.0f : 0.0f;
  }
  auto tf = TransferFunction::from_points("band", {{0.0, 0, 0, 0, 0},
                                                   {0.6, 0.2, 0.5, 1, 0},
                                                   {0.7, 0.2, 0.5, 1, 0.4},
                                                   {0.8, 1, 0.5, 0.2, 0}})
                .value();
  auto data = std::shared_ptr<const VolumeData>(d);
  VolumeSettings probe;
  auto r = VolumeRenderer::create(data, tf, probe).value();
  for (const double step : {0.5, 2.5}) {
    expect_skipping_exact(data, tf, step, orbit_camera(r->bounds(), 40, 1.1));
  }
}

// The cell margin (how far past a macro cell the value range is taken) and the empty-cell
// skip's landing are exact, not merely generous: with a transfer function opaque from the second
// value bin up, a segment adds something wherever either sample reads a bright voxel with any
// weight that survives the quantization, so a cell whose range missed a voxel that a skipped
// segment reads, or a skip one sample too far, shows. Sparse bright voxels, rays from every side
// grazing them, several steps (s + 0.5 a whole number or not), the scalar march and the lanes.
TEST(VolumeRenderer, SkippingIsExactNextToFaintReads) {
  auto d = std::make_shared<VolumeData>();
  const int n = 48;
  d->grid.dims[0] = d->grid.dims[1] = d->grid.dims[2] = n;
  d->grid.values.assign(static_cast<size_t>(n) * n * n, 0.0f);
  uint32_t h = 777;
  for (int i = 0; i < 24; ++i) {
    int c[3];
    for (int& v : c) {
      h = h * 1664525u + 1013904223u;
      v = static_cast<int>((h >> 8) % n);
    }
    d->grid.values[(static_cast<size_t>(c[2]) * n + c[1]) * n + c[0]] = 1.0f;
  }
  auto tf = TransferFunction::from_points("faint", {{0.0, 0, 0, 0, 0},
                                                    {0.0045, 0, 0, 0, 0},
                                                    {0.006, 0.8, 0.6, 0.3, 0.9},
                                                    {1.0, 0.8, 0.6, 0.3, 0.9}})
                .value();
  auto data = std::shared_ptr<const VolumeData>(d);
  using K = VolumeRenderer::MarchKernel;
  int64_t shown = 0;
  for (const double step : {0.37, 0.5, 1.0, 1.5, 2.5}) {
    VolumeSettings on;
    on.step_voxels = step;
    on.shading = false;
    on.termination_opacity = 1.0;
    VolumeSettings off = on;
    off.empty_space_skipping = false;
    auto a = VolumeRenderer::create(data, tf, on).value();
    auto b = VolumeRenderer::create(data, tf, off).value();
    ASSERT_GT(a->empty_cell_fraction(), 0.3) << "step " << step;
    int differing = 0;
    // Orbits, and views down the axes (rays nearly along an axis move a whole step on it).
    std::vector<Camera> cams;
    for (const double azimuth : {0.2, 1.4, 2.9, 4.4}) {
      cams.push_back(orbit_camera(a->bounds(), 48, azimuth + step));
    }
    for (const Vec3& eye : {Vec3(0.05, 0.03, 3.1), Vec3(-3.1, 0.02, 0.04), Vec3(0.03, 3.1, 0.05)}) {
      cams.push_back(look_at(eye, Vec3(0, 0, 0),
                             std::abs(eye.y) > 1 ? Vec3(0, 0, 1) : Vec3(0, 1, 0), 110, 96, 96));
    }
    for (const Camera& cam : cams) {
      for (const K k : {K::kScalar, K::kLanes, K::kLanesAvx2}) {
        if (!a->march_kernel_available(k)) continue;
        for (int y = 0; y < cam.height; ++y) {
          for (int x = 0; x < cam.width; ++x) {
            const VolumeTrace ta = a->trace_with(k, cam, x, y), tb = b->trace_with(k, cam, x, y);
            differing +=
                !(same_bits(ta.r, tb.r) && same_bits(ta.g, tb.g) && same_bits(ta.b, tb.b) &&
                  same_bits(ta.alpha, tb.alpha) && same_bits(ta.depth, tb.depth));
            shown += tb.alpha > 0;
          }
        }
      }
    }
    EXPECT_EQ(differing, 0) << "step " << step;
  }
  EXPECT_GT(shown, 2000) << "the rays must meet the bright voxels";
}

// The macro cells' value bins taken one axis at a time are the plain scan's, cell by cell: on
// grids whose sides are and are not whole cells, with a one-voxel axis, at steps that give
// margins from 1 to 17 voxels.
TEST(VolumeRenderer, CellScanMatchesThePlainScan) {
  const TransferFunction tf = TransferFunction::preset("builtin").value();
  const int dims[][3] = {{37, 41, 23}, {1, 9, 6}, {16, 16, 16}, {5, 1, 30}};
  int grids = 0;
  for (const auto& dim : dims) {
    auto d = std::make_shared<VolumeData>();
    for (int a = 0; a < 3; ++a) d->grid.dims[a] = dim[a];
    d->grid.values.resize(static_cast<size_t>(dim[0]) * dim[1] * dim[2]);
    uint32_t h = 99u + static_cast<uint32_t>(dim[0]);
    // A flat 0.3 with a few spikes of any value, so that cells' ranges differ.
    for (float& v : d->grid.values) {
      h = h * 1664525u + 1013904223u;
      const bool spike = (h >> 8) % 64 == 0;
      h = h * 1664525u + 1013904223u;
      v = spike ? static_cast<float>(h >> 8) / 16777216.0f : 0.3f;
    }
    auto data = std::shared_ptr<const VolumeData>(d);
    for (const double step : {0.37, 0.5, 1.5, 2.5, 16.0}) {
      VolumeSettings s;
      s.step_voxels = step;
      auto r = VolumeRenderer::create(data, tf, s).value();
      EXPECT_TRUE(r->cell_scan_agrees())
          << dim[0] << "x" << dim[1] << "x" << dim[2] << ", step " << step;
      ++grids;
    }
  }
  auto builtin = as_volume(make_builtin_volume(VolumeSettings{}));
  EXPECT_TRUE(builtin->cell_scan_agrees());
  EXPECT_EQ(grids, 20);
}

TEST(VolumeRenderer, RejectsBadSettingsAndGrids) {
  VolumeSettings s;
  s.step_voxels = 0;
  EXPECT_FALSE(VolumeRenderer::create(constant_volume(4, 0.5f), constant_tf(0.1), s).ok());
  s = VolumeSettings{};
  s.termination_opacity = 1.5;
  EXPECT_FALSE(VolumeRenderer::create(constant_volume(4, 0.5f), constant_tf(0.1), s).ok());

  VolumeSettings rs;
  VolumeGrid g;
  g.dims[0] = g.dims[1] = g.dims[2] = 2;
  g.values.assign(7, 0.5f);
  EXPECT_EQ(make_volume_renderer(g, rs).status().code(), StatusCode::kInvalidArgument);
  g.values.assign(8, 0.5f);
  g.values[3] = 1.5f;
  EXPECT_EQ(make_volume_renderer(g, rs).status().code(), StatusCode::kInvalidArgument);
  g.values[3] = 0.5f;
  g.dims[1] = 0;
  EXPECT_EQ(make_volume_renderer(g, rs).status().code(), StatusCode::kInvalidArgument);
  g.dims[1] = 2;
  EXPECT_TRUE(make_volume_renderer(g, rs).ok());
  rs.transfer_function = "/nonexistent/skin.tf";
  const Status bad_tf = make_volume_renderer(g, rs).status();
  EXPECT_EQ(bad_tf.code(), StatusCode::kNotFound);
  EXPECT_NE(bad_tf.message().find("skin.tf"), std::string::npos);
}

TEST(VolumeRenderer, BuiltinVolumeFillsTheUnitBox) {
  VolumeSettings rs;
  auto r = make_builtin_volume(rs);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->bounds().lo, Vec3(-1, -1, -1));
  EXPECT_EQ(r->bounds().hi, Vec3(1, 1, 1));
  EXPECT_EQ(r->background(), kVolumeBackground);
  EXPECT_NE(r->describe().find("tf=builtin"), std::string::npos);
  rs.transfer_function = "/nonexistent/x.tf";
  EXPECT_EQ(load_builtin_volume(rs).status().code(), StatusCode::kNotFound);
  EXPECT_NE(make_builtin_volume(rs), nullptr);  // falls back to the builtin preset
  // Several distinct features: all five iso-band values occur.
  const VolumeData d = make_builtin_volume_data(64);
  int near[5] = {0, 0, 0, 0, 0};
  const float levels[5] = {0.25f, 0.45f, 0.62f, 0.78f, 0.95f};
  for (float v : d.grid.values)
    for (int i = 0; i < 5; ++i) near[i] += std::fabs(v - levels[i]) < 0.01f;
  for (int i = 0; i < 5; ++i) EXPECT_GT(near[i], 20) << "level " << levels[i];
}

}  // namespace
}  // namespace ibrac

namespace ibrac {
namespace {

// An opaque ball of radius 0.75 around the center (values cross 0.5 there).
std::shared_ptr<const VolumeRenderer> ball_renderer(const ClipSettings& clip) {
  auto d = ball_volume();
  auto tf = TransferFunction::from_points("ball", {{0.45, 1, 1, 1, 0}, {0.5, 1, 1, 1, 1}}).value();
  VolumeSettings s;
  s.shading = false;
  s.clip = clip;
  return VolumeRenderer::create(d, tf, s).value();
}

struct Coverage {
  int pixels = 0;  // not background
  int right = 0;   // of them, with the pixel center right of the image center
  uint64_t hash = 0;
};

Coverage coverage(const ModelRenderer& r, const Camera& cam) {
  ColorImage color;
  render_frame(r, cam, &color, nullptr);
  Coverage c;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      if (!(color.at(x, y) == r.background())) {
        ++c.pixels;
        if (x + 0.5 > 0.5 * cam.width + 1) ++c.right;
      }
  c.hash = frame_hash(color);
  return c;
}

// A plane through the center, seen edge-on (the eye lies in it), keeps exactly the half disc
// of the ball's silhouette on the side its normal does not point to; a box cut at the same
// place keeps the same pixels; offsets +1 and -1 keep everything and nothing.
TEST(VolumeRenderer, ClipPlaneAndBoxKeepHalfTheBall) {
  const double dist = 4, focal = 150;
  const Camera cam = look_at(Vec3(0, 0, dist), Vec3(0, 0, 0), Vec3(0, 1, 0), focal, 96, 96);
  const double radius_px = focal * 0.75 / std::sqrt(dist * dist - 0.75 * 0.75);
  const double disc = std::numbers::pi * radius_px * radius_px;
  const Coverage full = coverage(*ball_renderer({}), cam);
  EXPECT_NEAR(full.pixels, disc, 0.04 * disc);

  ClipSettings plane;
  plane.plane = true;
  plane.normal = {1, 0, 0};  // cuts away +x, the right of the image
  const Coverage half = coverage(*ball_renderer(plane), cam);
  EXPECT_NEAR(half.pixels, disc / 2, 0.04 * disc / 2);
  EXPECT_NEAR(half.pixels, full.pixels / 2.0, 0.02 * full.pixels);
  EXPECT_EQ(half.right, 0);

  ClipSettings box;
  box.box = true;
  box.box_hi = {0.5, 1, 1};
  EXPECT_EQ(coverage(*ball_renderer(box), cam).hash, half.hash)
      << "the box cuts where the plane does";

  plane.offset = 1;
  EXPECT_EQ(coverage(*ball_renderer(plane), cam).hash, full.hash);
  plane.offset = -1;
  EXPECT_EQ(coverage(*ball_renderer(plane), cam).pixels, 0);
  // with_clip gives the same renderer as creating it clipped.
  plane.offset = 0;
  EXPECT_EQ(coverage(*ball_renderer({})->with_clip(plane).value(), cam).hash, half.hash);
}

// with_transfer_function and with_clip reuse the cells' value ranges and the shared segment
// table; what they render is what a renderer created from scratch renders, bit for bit, for
// steps that give the cells different margins.
TEST(VolumeRenderer, DerivedRenderersMatchFreshOnes) {
  auto data = std::make_shared<const VolumeData>(make_builtin_volume_data(48));
  const TransferFunction first = TransferFunction::preset("builtin").value();
  const TransferFunction second = TransferFunction::preset("grayscale").value();
  ClipSettings clip;
  clip.box = true;
  clip.box_lo = {0.2, 0.1, 0.0};
  clip.box_hi = {0.9, 1.0, 0.7};
  for (const double step : {0.5, 2.5}) {
    VolumeSettings s;
    s.step_voxels = step;
    const auto base = VolumeRenderer::create(data, first, s).value();
    const Camera cam = orbit_camera(base->bounds(), 40, 0.7);
    VolumeSettings clipped = s;
    clipped.clip = clip;
    const auto fresh_tf = VolumeRenderer::create(data, second, s).value();
    const auto fresh_clip = VolumeRenderer::create(data, first, clipped).value();
    EXPECT_EQ(coverage(*base->with_transfer_function(second).value(), cam).hash,
              coverage(*fresh_tf, cam).hash)
        << "step " << step;
    EXPECT_EQ(coverage(*base->with_clip(clip).value(), cam).hash, coverage(*fresh_clip, cam).hash)
        << "step " << step;
    EXPECT_NE(coverage(*fresh_tf, cam).hash, coverage(*base, cam).hash);
  }
}

TEST(VolumeRenderer, BadClipsAreRefused) {
  ClipSettings c;
  c.box = true;
  c.box_lo = {0.6, 0, 0};
  c.box_hi = {0.2, 1, 1};
  const Status s = ball_renderer({})->with_clip(c).status();
  EXPECT_NE(s.message().find("clip: box: x0 0.6 is not below x1 0.2"), std::string::npos)
      << s.message();
  c = ClipSettings{};
  c.plane = true;
  c.normal = {0, 0, 0};
  EXPECT_FALSE(ball_renderer({})->with_clip(c).ok());
  c.normal = {0, 1, 0};
  c.offset = 1.5;
  EXPECT_NE(ball_renderer({})->with_clip(c).status().message().find("offset"), std::string::npos);
}

}  // namespace
}  // namespace ibrac
