// Frames without records (EncoderConfig::code_records false, uncoded_frame.h) against the
// coders they stand in for: two encoders of the same stream, one coding its records, one not,
// must hold the same frames and references after every frame, bit for bit; the second writes
// no record.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/uncoded_frame.h"
#include "mesh/mesh_scene.h"

namespace ibrac {
namespace {

using testing::must;

void expect_same_reference(const std::optional<Reference>& a, const std::optional<Reference>& b,
                           const std::string& where) {
  ASSERT_EQ(a.has_value(), b.has_value()) << where;
  if (!a) return;
  EXPECT_EQ(a->frame_number, b->frame_number) << where;
  EXPECT_TRUE(a->camera == b->camera) << where;
  EXPECT_EQ(a->color.pixels, b->color.pixels) << where;
  EXPECT_EQ(a->depth_code, b->depth_code) << where;
  EXPECT_EQ(a->translucent, b->translucent) << where;
  EXPECT_EQ(a->view_dependent, b->view_dependent) << where;
  EXPECT_EQ(a->max_inv, b->max_inv) << where;
}

// `frames` cameras from `camera(f)` through two encoders; every third frame also asks for its
// own depth (request_frame_depth), and the last is an encode_rest. Returns how many frames
// left a reference with marked pixels (5.6).
template <class CameraAt>
int expect_uncoded_same(std::shared_ptr<const ModelRenderer> renderer, int w, int h,
                        EncoderConfig cfg, int frames, CameraAt camera, const std::string& name) {
  EncoderConfig uncoded = cfg;
  uncoded.code_records = false;
  auto coder = std::move(Encoder::create(renderer, w, h, cfg).value());
  auto plain = std::move(Encoder::create(renderer, w, h, uncoded).value());
  int intra = 0, predicted = 0, marked = 0;
  for (int f = 0; f < frames; ++f) {
    const std::string where = name + " frame " + std::to_string(f);
    if (f % 3 == 2) {
      coder->request_frame_depth();
      plain->request_frame_depth();
    }
    const Camera cam = camera(f);
    StatusOr<EncodedFrame> a =
        f == frames - 1 ? coder->encode_rest(cam, nullptr) : coder->encode(cam);
    StatusOr<EncodedFrame> b =
        f == frames - 1 ? plain->encode_rest(cam, nullptr) : plain->encode(cam);
    if (!a.ok() || !b.ok()) {
      ADD_FAILURE() << where;
      return marked;
    }
    EXPECT_FALSE(a->record.empty()) << where;
    EXPECT_TRUE(b->record.empty()) << where;
    EXPECT_EQ(b->stats.bytes, 0u) << where;
    EXPECT_EQ(a->stats.type, b->stats.type) << where;
    EXPECT_EQ(a->stats.residual_pixels, b->stats.residual_pixels) << where;
    EXPECT_EQ(a->derived.pixels, b->derived.pixels) << where;
    EXPECT_EQ(a->depth_code, b->depth_code) << where;
    expect_same_reference(coder->reference(), plain->reference(), where);
    marked += coder->reference() && !coder->reference()->view_dependent.empty();
    (a->stats.type == FrameType::kIntra ? intra : predicted) += 1;
  }
  // The stream must have had both kinds of frame to compare.
  EXPECT_GE(intra, 2) << name;
  EXPECT_GE(predicted, 2) << name;
  return marked;
}

TEST(UncodedFrame, BuiltinScenesAsCoded) {
  for (const std::string scene : {"volume", "mesh"})
    for (bool derived : {false, true}) {
      auto renderer = testing::coarse_builtin(scene);
      EncoderConfig cfg;
      cfg.threads = 1;
      cfg.max_angle = 7;
      cfg.derived_references = derived;
      const Vec3 c = stream_bounds(renderer->bounds()).center();
      const double dist = 1.0 * length(renderer->bounds().hi - renderer->bounds().lo);
      expect_uncoded_same(
          renderer, 64, 48, cfg, 9,
          [&](int f) { return testing::orbit_camera(c, dist, 3.0 * f, 64, 48, 60); },
          scene + (derived ? " derived" : ""));
    }
}

// A red sphere over a mirror (view_dependent_test.cpp's scene): marked pixels, so the planes
// of 5.6 of I-frames and of derived references are settled as their coders settle them.
TEST(UncodedFrame, MarkedPixelsAsCoded) {
  MeshScene scene = testing::mirror_sphere_scene();
  MeshSettings ms = testing::fast_settings().mesh;
  ms.max_bounces = 1;
  ms.view_dependent_threshold = 0.05;
  auto renderer = must(make_mesh_renderer(scene, ms));
  for (bool derived : {false, true}) {
    EncoderConfig cfg;
    cfg.threads = 1;
    cfg.max_angle = 8;
    cfg.max_residual = 1;
    cfg.derived_references = derived;
    const int marked = expect_uncoded_same(
        renderer, 64, 48, cfg, 8,
        [](int f) {
          return look_at(Vec3(0.3 * f, 1.6, 3.0), Vec3(0, 0.3, 0), Vec3(0, 1, 0), 60, 64, 48);
        },
        derived ? "mirror derived" : "mirror");
    EXPECT_GT(marked, 0) << derived;
  }
}

TEST(UncodedFrame, FlagsSettleAsTheirCoders) {
  const std::vector<uint16_t> depth = {0, 5, 0, 7, 9, 0};
  std::vector<uint8_t> all = {1, 2, 0, 1, 0, 3};
  settle_view_flags(all.size(), depth.data(), all.data());
  EXPECT_EQ(all, (std::vector<uint8_t>{0, 1, 0, 1, 0, 0}));
  std::vector<uint8_t> some = {1, 2, 4, 1, 0, 3};
  const uint32_t pixels[] = {0, 1, 4};
  settle_residual_view_flags(pixels, depth.data(), some.data());
  EXPECT_EQ(some, (std::vector<uint8_t>{0, 1, 4, 1, 0, 3}));
}

TEST(UncodedFrame, RecordsNeedNearZero) {
  EncoderConfig cfg;
  cfg.code_records = false;
  cfg.near = 2;
  EXPECT_FALSE(check_encoder_config(64, 48, cfg).ok());
  cfg.near = 0;
  EXPECT_TRUE(check_encoder_config(64, 48, cfg).ok());
}

}  // namespace
}  // namespace ibrac
