// The mesh renderer against closed-form values: a plane's depth, a sphere's silhouette, a
// shadow's darkness; and render_pixels against render_frame, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <numeric>
#include <random>

#include "base/camera.h"
#include "base/hash.h"
#include "mesh/mesh_scene.h"

namespace ibrac {
namespace {

MeshSettings plain_settings() {
  MeshSettings s;
  s.shadows = true;
  s.max_bounces = 0;
  s.ao_samples = 0;
  return s;
}

std::shared_ptr<const ModelRenderer> must(StatusOr<std::shared_ptr<const ModelRenderer>> r) {
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : nullptr;
}

// A fronto-parallel plane at distance 5: the view depth is 5 at every pixel, corners included.
TEST(MeshRenderer, FrontoParallelPlaneHasConstantViewDepth) {
  MeshScene scene;
  append_quad(&scene.mesh, Vec3(-40, -40, -5), Vec3(80, 0, 0), Vec3(0, 80, 0));
  auto r = must(make_mesh_renderer(scene, plain_settings()));
  ASSERT_TRUE(r);
  const Camera cam = look_at(Vec3(0, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0), 40, 64, 48);
  DepthImage depth;
  ColorImage color;
  render_frame(*r, cam, &color, &depth);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) ASSERT_NEAR(depth.at(x, y), 5.0, 5e-4) << x << "," << y;
}

// A tilted camera over the same kind of plane: depth t = (z_plane - C.z) / d.z per pixel.
TEST(MeshRenderer, TiltedCameraDepthMatchesRayPlaneIntersection) {
  MeshScene scene;
  append_quad(&scene.mesh, Vec3(-60, -60, -7), Vec3(120, 0, 0), Vec3(0, 120, 0));
  auto r = must(make_mesh_renderer(scene, plain_settings()));
  ASSERT_TRUE(r);
  const Camera cam = look_at(Vec3(0.3, -0.2, 1.0), Vec3(2, 1, -7), Vec3(0, 1, 0), 50, 40, 30);
  DepthImage depth;
  render_frame(*r, cam, nullptr, &depth);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Vec3 d = cam.pixel_ray(x, y);
      const double expected = (-7 - cam.position.z) / d.z;
      ASSERT_NEAR(depth.at(x, y), expected, 1e-4 * expected) << x << "," << y;
    }
  }
}

// A sphere of radius r at distance D on the optical axis covers a disc of radius
// f * r / sqrt(D^2 - r^2) pixels around the image center.
TEST(MeshRenderer, SphereSilhouetteMatchesProjectedDisc) {
  MeshScene scene;
  append_uv_sphere(&scene.mesh, Vec3(0, 0, 0), 1.0, 512);
  auto r = must(make_mesh_renderer(scene, plain_settings()));
  ASSERT_TRUE(r);
  const double dist = 6.0, focal = 600.0;
  const Camera cam = look_at(Vec3(0.0, 0.0, dist), Vec3(0, 0, 0), Vec3(0, 1, 0), focal, 256, 256);
  DepthImage depth;
  ColorImage color;
  render_frame(*r, cam, &color, &depth);
  double count = 0, sx = 0, sy = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      if (depth.at(x, y) == kBackgroundDepth) {
        EXPECT_EQ(color.at(x, y), r->background());
        continue;
      }
      EXPECT_GE(depth.at(x, y), dist - 1.0 - 1e-6);
      count += 1;
      sx += x + 0.5;
      sy += y + 0.5;
    }
  }
  const double rho = focal / std::sqrt(dist * dist - 1.0);
  const double area = std::numbers::pi * rho * rho;
  EXPECT_NEAR(count, area, 0.01 * area);
  EXPECT_NEAR(sx / count, 128.0, 0.25);
  EXPECT_NEAR(sy / count, 128.0, 0.25);
  // The nearest point's depth is D - r (the pole facing the camera is a vertex).
  EXPECT_NEAR(depth.at(128, 128), dist - 1.0, 2e-3);
}

double srgb(double x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
}

// A square occluder between a light and the ground: the ground under it gets only the
// ambient term; with shadows off it gets the direct light too.
TEST(MeshRenderer, ShadowedGroundGetsOnlyAmbientLight) {
  MeshScene scene;
  append_quad(&scene.mesh, Vec3(-10, 0, 10), Vec3(20, 0, 0), Vec3(0, 0, -20));
  append_quad(&scene.mesh, Vec3(-0.5, 1, 0.5), Vec3(1, 0, 0), Vec3(0, 0, -1));
  scene.lights = {PointLight{Vec3(0, 10, 0), Vec3(0.6, 0.6, 0.6)}};
  const Camera cam = look_at(Vec3(3, 0.5, 0), Vec3(0, 0, 0), Vec3(0, 1, 0), 100, 33, 33);
  MeshSettings on = plain_settings(), off = plain_settings();
  off.shadows = false;
  auto shadowed = must(make_mesh_renderer(scene, on));
  auto lit = must(make_mesh_renderer(scene, off));
  ASSERT_TRUE(shadowed && lit);
  const RenderSample s = shadowed->render_pixel(cam, 16, 16);
  const RenderSample l = lit->render_pixel(cam, 16, 16);
  EXPECT_NEAR(s.depth, length(cam.position), 1e-4);
  const double ambient = 255 * srgb(0.8 * 0.08);
  EXPECT_NEAR(s.color.r, ambient, 1.0);
  EXPECT_NEAR(s.color.g, ambient, 1.0);
  EXPECT_GT(l.color.r, s.color.r + 60);
}

// A perfect mirror at z = -5 in front of the camera and a matte wall at z = +5 behind it: the
// mirror shows what a camera mirrored through z = -5 sees of the wall alone, pixel by pixel.
TEST(MeshRenderer, MirrorShowsTheMirroredView) {
  MeshScene wall;
  wall.mesh.materials = {Material{Vec3(0.5, 0.6, 0.7), 0.0, 1, 0.0}};
  append_quad(&wall.mesh, Vec3(-40, -40, 5), Vec3(0, 80, 0), Vec3(80, 0, 0));
  wall.lights = {PointLight{Vec3(1, 3, 2), Vec3(1, 1, 1)}};
  MeshScene both = wall;
  both.mesh.materials.push_back(Material{Vec3(0, 0, 0), 0.0, 1, 1.0});
  append_quad(&both.mesh, Vec3(-40, -40, -5), Vec3(80, 0, 0), Vec3(0, 80, 0), 1);
  MeshSettings one_bounce = plain_settings();
  one_bounce.max_bounces = 1;
  auto mirror = must(make_mesh_renderer(both, one_bounce));
  auto no_bounce = must(make_mesh_renderer(both, plain_settings()));
  auto direct = must(make_mesh_renderer(wall, plain_settings()));
  ASSERT_TRUE(mirror && no_bounce && direct);
  const Camera cam = look_at(Vec3(0, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0), 30, 32, 24);
  Camera mirrored = cam;  // reflected through z = -5: a left-handed camera
  mirrored.position = Vec3(0, 0, -10);
  mirrored.forward = Vec3(0, 0, 1);
  int lit = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const RenderSample m = mirror->render_pixel(cam, x, y);
      const RenderSample d = direct->render_pixel(mirrored, x, y);
      EXPECT_NEAR(m.depth, 5.0, 1e-4);
      EXPECT_NEAR(m.color.r, d.color.r, 1);
      EXPECT_NEAR(m.color.g, d.color.g, 1);
      EXPECT_NEAR(m.color.b, d.color.b, 1);
      EXPECT_EQ(no_bounce->render_pixel(cam, x, y).color, Rgb8{});  // black without bounces
      lit += d.color.b > 60;
    }
  }
  EXPECT_GT(lit, cam.width * cam.height / 2);
}

// What the codec relies on: a scattered pixel list, in any order, gives exactly the values of
// the full frame, with ambient occlusion and reflections on.
TEST(MeshRenderer, PixelListEqualsFullFrameBitForBit) {
  MeshSettings settings;
  settings.shadows = true;
  settings.max_bounces = 2;
  settings.ao_samples = 8;
  auto r = make_builtin_mesh(settings);
  const Camera cam = look_at(Vec3(1.5, 2.2, 4.5), Vec3(0, 0.6, 0), Vec3(0, 1, 0), 90, 96, 72);
  ColorImage color;
  DepthImage depth;
  render_frame(*r, cam, &color, &depth);
  std::vector<uint32_t> indices;
  for (uint32_t i = 0; i < color.size(); i += 3) indices.push_back(i);
  std::shuffle(indices.begin(), indices.end(), std::mt19937(7));
  std::vector<RenderSample> out(indices.size());
  render_pixels(*r, cam, indices, out);
  int background = 0;
  for (size_t k = 0; k < indices.size(); ++k) {
    ASSERT_EQ(out[k].color, color[indices[k]]) << "pixel " << indices[k];
    ASSERT_EQ(std::memcmp(&out[k].depth, &depth[indices[k]], sizeof(float)), 0);
    background += out[k].depth == kBackgroundDepth;
  }
  EXPECT_LT(background, static_cast<int>(indices.size()) / 2);  // the scene fills the view
  ColorImage again;
  render_frame(*r, cam, &again, nullptr);
  EXPECT_EQ(frame_hash(again), frame_hash(color));
}

TEST(MeshRenderer, BuiltinSceneIsLargeAndOnTheGround) {
  const MeshScene scene = builtin_mesh_scene();
  EXPECT_GE(scene.mesh.triangles.size(), 100000u);
  const Aabb box = triangle_bounds(scene.mesh);
  EXPECT_EQ(box.lo.y, 0.0);
  auto r = make_builtin_mesh(MeshSettings{});
  EXPECT_NE(r->describe().find("triangles"), std::string::npos);
  EXPECT_LE(r->bounds().lo.y, 0.0);
}

TEST(MeshRenderer, RejectsUnusableScenes) {
  EXPECT_FALSE(make_mesh_renderer(MeshScene{}, plain_settings()).ok());
  MeshScene nan_scene;
  append_quad(&nan_scene.mesh, Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  nan_scene.mesh.positions[2].y = std::nan("");
  auto nan_result = make_mesh_renderer(nan_scene, plain_settings());
  ASSERT_FALSE(nan_result.ok());
  EXPECT_NE(nan_result.status().message().find("non-finite"), std::string::npos);
  MeshScene bad_index;
  append_quad(&bad_index.mesh, Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  bad_index.mesh.triangles[1][2] = 99;
  EXPECT_FALSE(make_mesh_renderer(bad_index, plain_settings()).ok());
  MeshScene bad_material;
  append_quad(&bad_material.mesh, Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), 3);
  EXPECT_FALSE(make_mesh_renderer(bad_material, plain_settings()).ok());
}

TEST(MeshScene, RecognizesMeshFileNames) {
  EXPECT_TRUE(is_mesh_file("a/bunny.obj"));
  EXPECT_TRUE(is_mesh_file("DRAGON.PLY.GZ"));
  EXPECT_TRUE(is_mesh_file("x.stl"));
  EXPECT_TRUE(is_mesh_file("x.glb"));
  EXPECT_TRUE(is_mesh_file("x.gltf.gz"));
  EXPECT_TRUE(is_mesh_file("x.off"));
  EXPECT_FALSE(is_mesh_file("brainsmall.den"));
  EXPECT_FALSE(is_mesh_file("head.nii.gz"));
  EXPECT_FALSE(is_mesh_file("obj"));
  EXPECT_FALSE(is_mesh_file(".gz"));
}

}  // namespace
}  // namespace ibrac

namespace ibrac {
namespace {

int pixels_not_background(const ModelRenderer& r, const Camera& cam, int* right, uint64_t* hash) {
  ColorImage color;
  render_frame(r, cam, &color, nullptr);
  int n = 0;
  *right = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      if (!(color.at(x, y) == r.background())) {
        ++n;
        if (x + 0.5 > 0.5 * cam.width + 1) ++*right;
      }
  *hash = frame_hash(color);
  return n;
}

// A plane through the sphere's center that holds the eye: the hits on its +x side are
// skipped, so exactly the left half disc of the silhouette stays (the cut is seen edge-on).
TEST(MeshRenderer, ClipPlaneKeepsHalfTheSphere) {
  MeshScene scene;
  append_uv_sphere(&scene.mesh, Vec3(0, 0, 0), 1.0, 256);
  MeshSettings s = plain_settings();
  auto full = must(make_mesh_renderer(scene, s));
  ASSERT_TRUE(full);
  const double dist = 6.0, focal = 300.0;
  const Camera cam = look_at(Vec3(0.0, 0.0, dist), Vec3(0, 0, 0), Vec3(0, 1, 0), focal, 160, 160);
  const double radius_px = focal / std::sqrt(dist * dist - 1);
  const double disc = std::numbers::pi * radius_px * radius_px;
  int right = 0;
  uint64_t full_hash = 0, hash = 0;
  const int all = pixels_not_background(*full, cam, &right, &full_hash);
  EXPECT_NEAR(all, disc, 0.01 * disc);
  ClipSettings clip;
  clip.plane = true;
  clip.normal = {1, 0, 0};
  s.clip = clip;
  auto half = must(make_mesh_renderer(scene, s));
  ASSERT_TRUE(half);
  const int kept = pixels_not_background(*half, cam, &right, &hash);
  EXPECT_NEAR(kept, disc / 2, 0.015 * disc / 2);
  EXPECT_EQ(right, 0) << "nothing of the cut-away side";
  EXPECT_EQ(half->clip(), clip);
  // The box that keeps x below the center does the same.
  ClipSettings box;
  box.box = true;
  box.box_hi = {0.5, 1, 1};
  uint64_t box_hash = 0;
  EXPECT_EQ(pixels_not_background(*full->with_clip(box).value(), cam, &right, &box_hash), kept);
  // Clipping nothing gives the unclipped renderer's image.
  EXPECT_EQ(full->with_clip(ClipSettings{}).value().get(), full.get());
  clip.offset = 1;
  pixels_not_background(*half->with_clip(clip).value(), cam, &right, &hash);
  EXPECT_EQ(hash, full_hash);
}

// What a clip removes is gone for every ray: it neither shows nor casts a shadow, and the
// ground stays: a sphere clipped away entirely leaves the image of the ground alone.
TEST(MeshRenderer, ClippedAwayGeometryCastsNoShadowAndTheGroundStays) {
  MeshScene ground;
  append_quad(&ground.mesh, Vec3(-4, 0, 4), Vec3(8, 0, 0), Vec3(0, 0, -8));
  ground.ground_end = static_cast<uint32_t>(ground.mesh.triangles.size());
  ground.lights = {PointLight{Vec3(0.5, 5, 0.5), Vec3(1, 1, 1)}};
  MeshScene with_sphere = ground;
  append_uv_sphere(&with_sphere.mesh, Vec3(0, 1, 0), 0.8, 64);
  MeshSettings s = plain_settings();
  const Camera cam = look_at(Vec3(0, 3, 6), Vec3(0, 0.5, 0), Vec3(0, 1, 0), 80, 96, 72);
  int right = 0;
  uint64_t alone = 0, clipped = 0, shown = 0;
  pixels_not_background(*must(make_mesh_renderer(ground, s)), cam, &right, &alone);
  pixels_not_background(*must(make_mesh_renderer(with_sphere, s)), cam, &right, &shown);
  s.clip.plane = true;
  s.clip.normal = {0, 1, 0};
  s.clip.offset = -1;  // below everything of the sphere: all of it is cut away
  pixels_not_background(*must(make_mesh_renderer(with_sphere, s)), cam, &right, &clipped);
  EXPECT_NE(shown, alone);
  EXPECT_EQ(clipped, alone);
}

}  // namespace
}  // namespace ibrac

namespace ibrac {
namespace {

double linear_of(uint8_t v) {
  const double s = v / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

// --spp: a plane whose edge runs down the middle of pixel column 32 covers half of each of
// that column's samples (4 rays at 1/8, 3/8, 5/8, 7/8 across): the pixel is the average of the
// plane and the background in linear light, with the plane's depth; covered and empty pixels
// are what one ray gives, and the result does not depend on the threads.
TEST(MeshRenderer, SupersamplingAveragesAnEdgePixelInLinearLight) {
  const int w = 64, h = 16;
  const double focal = 50, z = 5;
  const double edge = (32.5 - 0.5 * w) * z / focal;  // world x seen at the middle of column 32
  MeshScene scene;
  append_quad(&scene.mesh, Vec3(-40, -40, -z), Vec3(40 + edge, 0, 0), Vec3(0, 80, 0));
  MeshSettings one = plain_settings(), four = plain_settings();
  four.samples_per_pixel = 4;
  auto r1 = must(make_mesh_renderer(scene, one));
  auto r4 = must(make_mesh_renderer(scene, four));
  ASSERT_TRUE(r1 && r4);
  const Camera cam = look_at(Vec3(0, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0), focal, w, h);
  ColorImage c1, c4, again;
  DepthImage d1, d4;
  render_frame(*r1, cam, &c1, &d1);
  render_frame(*r4, cam, &c4, &d4);
  const std::vector<uint32_t> all = [&] {
    std::vector<uint32_t> v(static_cast<size_t>(w * h));
    std::iota(v.begin(), v.end(), 0u);
    return v;
  }();
  std::vector<RenderSample> listed(all.size());
  render_pixels(*r4, cam, all, listed);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const RenderSample& s = listed[static_cast<size_t>(y * w + x)];
      ASSERT_EQ(s.color, c4.at(x, y)) << "pixel list vs frame at " << x << "," << y;
      ASSERT_EQ(s.depth, d4.at(x, y));
    }
  }
  const int y = h / 2;
  const Rgb8 plane = c1.at(10, y), bg = r1->background();
  ASSERT_NE(plane, bg);
  for (int x : {5, 20, 31}) {  // covered: within a level of the one-ray render
    EXPECT_NEAR(c4.at(x, y).r, c1.at(x, y).r, 1) << x;
    EXPECT_NEAR(d4.at(x, y), z, 1e-4) << x;
  }
  for (int x : {33, 50, 63}) {  // empty: exactly the background
    EXPECT_EQ(c4.at(x, y), bg) << x;
    EXPECT_EQ(d4.at(x, y), kBackgroundDepth) << x;
  }
  const double want = 0.5 * (linear_of(c4.at(31, y).g) + linear_of(bg.g));
  EXPECT_NEAR(linear_of(c4.at(32, y).g), want, 0.01 * want + 0.002);
  EXPECT_NE(c4.at(32, y), c4.at(31, y));
  EXPECT_NE(c4.at(32, y), bg);
  EXPECT_NEAR(d4.at(32, y), z, 1e-4) << "an edge pixel takes the nearest sample's depth";
  EXPECT_NE(r4->describe().find("4 samples per pixel"), std::string::npos) << r4->describe();
}

// A quad whose right edge is seen at image column `edge_column` of row-centered cameras
// (64x16, focal 50, the quad 5 in front): the outlines of the tests below.
struct EdgeScene {
  MeshScene scene;
  Camera camera;
};
EdgeScene edge_scene(double edge_column) {
  const int w = 64, h = 16;
  const double focal = 50, z = 5;
  EdgeScene e;
  append_quad(&e.scene.mesh, Vec3(-40, -40, -z),
              Vec3(40 + (edge_column - 0.5 * w) * z / focal, 0, 0), Vec3(0, 80, 0));
  e.camera = look_at(Vec3(0, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0), focal, w, h);
  return e;
}

MeshSettings four_rays() {
  MeshSettings s = plain_settings();
  s.samples_per_pixel = 4;
  return s;
}

TEST(MeshRenderer, TentFilterSpreadsRaysBeyondThePixel) {
  // The edge 0.05 pixel into column 32: its box rays (x + 0.125 ..) all miss, the tent's
  // first (x + 0.5 - 0.5) meets the quad.
  const EdgeScene e = edge_scene(32.05);
  const MeshSettings box = four_rays();
  MeshSettings tent = four_rays();
  tent.pixel_filter = PixelFilter::kTent;
  auto rb = must(make_mesh_renderer(e.scene, box));
  auto rt = must(make_mesh_renderer(e.scene, tent));
  ASSERT_TRUE(rb && rt);
  const int y = 8;
  const Rgb8 bg = rb->background();
  EXPECT_EQ(rb->render_pixel(e.camera, 32, y).color, bg);
  const RenderSample t32 = rt->render_pixel(e.camera, 32, y);
  EXPECT_NE(t32.color, bg);
  EXPECT_NEAR(t32.depth, 5, 1e-4);
  EXPECT_EQ(rt->render_pixel(e.camera, 34, y).color, bg);
  // The same on every call and in a pixel list as in a frame.
  ColorImage frame;
  render_frame(*rt, e.camera, &frame, nullptr);
  const uint32_t index[] = {static_cast<uint32_t>(y * 64 + 32)};
  RenderSample listed[1];
  render_pixels(*rt, e.camera, index, listed);
  EXPECT_EQ(listed[0].color, frame.at(32, y));
  EXPECT_EQ(listed[0].color, t32.color);
  EXPECT_NE(rt->describe().find("(tent)"), std::string::npos) << rt->describe();
}

TEST(MeshRenderer, SilhouetteMarginAndMarksAroundAnOutline) {
  const EdgeScene e = edge_scene(32.5);  // column 32 half covered
  const MeshSettings plain = four_rays();
  MeshSettings margin = four_rays();
  margin.silhouette_margin = 1.5;
  MeshSettings marked = margin;
  marked.mark_silhouettes = true;
  auto rp = must(make_mesh_renderer(e.scene, plain));
  auto rm = must(make_mesh_renderer(e.scene, margin));
  auto rk = must(make_mesh_renderer(e.scene, marked));
  ASSERT_TRUE(rp && rm && rk);
  const int y = 8;
  const Rgb8 bg = rp->background();
  EXPECT_EQ(rp->render_pixel(e.camera, 33, y).depth, kBackgroundDepth);
  // Column 33's ray 1.5 pixels left (x 32.0) meets the quad: the background's color, the
  // quad's depth; column 40 is farther than the margin from it.
  const RenderSample m33 = rm->render_pixel(e.camera, 33, y);
  EXPECT_EQ(m33.color, bg);
  EXPECT_NEAR(m33.depth, 5, 1e-4);
  EXPECT_FALSE(m33.view_dependent);
  EXPECT_EQ(rm->render_pixel(e.camera, 40, y).depth, kBackgroundDepth);
  // Colors never change with the margin or the marks.
  for (int x : {20, 31, 32, 33, 40}) {
    EXPECT_EQ(rp->render_pixel(e.camera, x, y).color, rm->render_pixel(e.camera, x, y).color) << x;
    EXPECT_EQ(rp->render_pixel(e.camera, x, y).color, rk->render_pixel(e.camera, x, y).color) << x;
  }
  // Marked: the mixed pixel (32) and the margin's (33), not the inside (20, 31) nor beyond (40).
  EXPECT_TRUE(rk->render_pixel(e.camera, 32, y).view_dependent);
  EXPECT_TRUE(rk->render_pixel(e.camera, 33, y).view_dependent);
  for (int x : {20, 31, 40}) EXPECT_FALSE(rk->render_pixel(e.camera, x, y).view_dependent) << x;
  EXPECT_FALSE(rm->render_pixel(e.camera, 32, y).view_dependent);
}

}  // namespace
}  // namespace ibrac

namespace ibrac {
namespace {

// View-dependent pixels: over a mirror floor, the sphere's mirror image is marked and the
// floor that mirrors the sky is not; a matte sphere is not, a shiny one only at its
// highlight; the mark never changes a color, and threshold 0 marks nothing.
TEST(MeshRenderer, MarksMirrorImagesAndHighlightsAsViewDependent) {
  const int w = 64, h = 48;
  auto scene_with = [](double sphere_specular) {
    MeshScene scene;
    scene.mesh.materials = {Material{{0.3, 0.3, 0.3}, 0.0, 10, 0.8},
                            Material{{0.8, 0.2, 0.1}, sphere_specular, 20, 0.0}};
    append_quad(&scene.mesh, Vec3(-3, 0, 3), Vec3(6, 0, 0), Vec3(0, 0, -6), 0);
    append_uv_sphere(&scene.mesh, Vec3(0, 0.6, 0), 0.5, 32, 1);
    scene.ambient = {0.3, 0.3, 0.3};  // the sphere's unlit underside, mirrored, is marked too
    return scene;
  };
  const Camera cam = look_at(Vec3(0, 1.2, 3.0), Vec3(0, 0.2, 0), Vec3(0, 1, 0), 60, w, h);
  MeshSettings on = plain_settings(), off = plain_settings();
  on.max_bounces = off.max_bounces = 1;
  on.view_dependent_threshold = 0.05;
  off.view_dependent_threshold = 0;
  for (double spec : {0.0, 0.9}) {
    auto r_on = must(make_mesh_renderer(scene_with(spec), on));
    auto r_off = must(make_mesh_renderer(scene_with(spec), off));
    ColorImage c_on, c_off;
    DepthImage d_on;
    std::vector<uint8_t> marks, none;
    render_frame(*r_on, cam, &c_on, &d_on, nullptr, &marks);
    render_frame(*r_off, cam, &c_off, nullptr, nullptr, &none);
    EXPECT_EQ(c_on.pixels, c_off.pixels);
    EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
    int mirror_marked = 0, sphere_marked = 0, sphere = 0, sky_floor_marked = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        const Vec3 p = cam.position + cam.pixel_ray(x, y) * d_on.at(x, y);
        const bool on_sphere = length(p - Vec3(0, 0.6, 0)) < 0.51;
        // Floor points whose mirror ray (towards the eye's image below the floor) passes the
        // sphere's mirror image: the eye's image is at y = -1.2.
        const Vec3 eye_image(cam.position.x, -cam.position.y, cam.position.z);
        const Vec3 to_p = normalize(p - eye_image);
        const Vec3 c = Vec3(0, 0.6, 0) - eye_image;
        const double along = dot(c, to_p);
        const double miss = length(c - to_p * along);
        const bool shows_sphere = !on_sphere && miss < 0.45;
        const bool shows_sky = !on_sphere && miss > 0.6;
        if (on_sphere) {
          ++sphere;
          sphere_marked += marks[i];
        } else if (shows_sphere) {
          mirror_marked += marks[i] == 0 ? 0 : 1;
          EXPECT_EQ(marks[i], 1) << x << "," << y;
        } else if (shows_sky) {
          sky_floor_marked += marks[i];
        }
      }
    EXPECT_GT(mirror_marked, 20);
    EXPECT_EQ(sky_floor_marked, 0);
    if (spec == 0.0) {
      EXPECT_EQ(sphere_marked, 0);
    }
    if (spec > 0.0) {
      EXPECT_GT(sphere_marked, 0);
      EXPECT_LT(sphere_marked, sphere / 2);
    }
  }
}

}  // namespace
}  // namespace ibrac
