// References placed ahead (references_ahead.h): the planner's windows, and the video encoder
// that renders a reference before the frames it serves.
#include <gtest/gtest.h>

#include <algorithm>

#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/references_ahead.h"
#include "encoder/video_stream_encoder.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

std::vector<Camera> orbit(const ModelRenderer& r, int frames, double step) {
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = step;
  return *make_camera_path(spec, r.bounds(), 64, 48);
}

std::string windows_text(const std::vector<PlacedReference>& w) {
  std::string s;
  for (const PlacedReference& p : w)
    s += std::to_string(p.first_frame) + "<" + std::to_string(p.reference_frame) + ">" +
         std::to_string(p.last_frame) + " ";
  return s;
}

TEST(ReferencesAhead, WindowsCenterEachReference) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 16, 2.0);
  const Vec3 c = stream_bounds(renderer->bounds()).center();
  // 2 degrees a frame, at most 6.5 from the reference on either side: 3 frames each way.
  EXPECT_EQ(windows_text(place_references_centered(cams, c, 6.5)), "0<3>6 7<10>13 14<15>15 ");
  // Less than one step: every frame is its own reference.
  EXPECT_EQ(windows_text(place_references_centered(orbit(*renderer, 3, 2.0), c, 1.0)),
            "0<0>0 1<1>1 2<2>2 ");
  EXPECT_TRUE(place_references_centered(cams, c, 0.0).empty());  // off: the plain policy
  EXPECT_TRUE(place_references_centered({}, c, 6.0).empty());
}

TEST(ReferencesAhead, PlacedReferenceIsShownExactlyAndCarriesTheDepth) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 4, 2.0);
  VideoStreamConfig config;
  config.ibrac.max_angle = 6.5;
  config.ibrac.max_residual = 1.0;
  config.video.codec = video::Codec::kVp9;  // the quickest encoder here
  auto enc = std::move(VideoStreamEncoder::create(renderer, 64, 48, config).value());
  ASSERT_TRUE(enc->place_reference(cams[2], 2).ok());
  for (size_t f = 0; f < cams.size(); ++f) {
    StatusOr<VideoStreamFrame> frame = enc->encode(cams[f]);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    // Frames 0, 1 and 3 are predicted from the reference of frame 2, which shows it as it is
    // and is where its depth goes (it pairs with that frame's decoded picture).
    EXPECT_EQ(frame->stats.type, f == 2 ? FrameType::kIntra : FrameType::kPredicted) << f;
    EXPECT_EQ(frame->preview_depth, f == 2) << f;
    if (f == 2) {
      ColorImage full;
      render_frame(*renderer, cams[2], &full, nullptr);
      EXPECT_EQ(frame->built.pixels, full.pixels);
      EXPECT_EQ(frame->rendered_fraction, 1.0);
    } else {
      EXPECT_LT(frame->rendered_fraction, 0.5) << f;
    }
  }
}

// Encoder::request_frame_depth: the next P-frame's own depth codes are what the same frame kept
// as a derived reference would hold (R_I's estimates where it proved a hit, R_M's depth where it
// ray-cast), and only that frame gives them.
TEST(ReferencesAhead, RequestedFrameDepthIsTheDerivedReferencesDepth) {
  auto renderer = make_builtin_volume(testing::fast_settings().volume);
  const auto cams = orbit(*renderer, 3, 4.0);
  EncoderConfig derived;
  derived.derived_references = true;
  derived.max_residual = 1.0;
  EncoderConfig plain = derived;
  plain.derived_references = false;
  auto a = std::move(Encoder::create(renderer, 64, 48, derived).value());
  auto b = std::move(Encoder::create(renderer, 64, 48, plain).value());
  ASSERT_TRUE(a->encode(cams[0]).ok());
  ASSERT_TRUE(b->encode(cams[0]).ok());
  b->request_frame_depth();
  StatusOr<EncodedFrame> fa = a->encode(cams[1]);
  StatusOr<EncodedFrame> fb = b->encode(cams[1]);
  ASSERT_TRUE(fa.ok() && fb.ok());
  ASSERT_EQ(fb->stats.type, FrameType::kPredicted);
  EXPECT_GT(fb->stats.residual_pixels, 0u);  // R_M's depth is part of it
  EXPECT_TRUE(fa->depth_code.empty());       // not asked for
  ASSERT_TRUE(a->reference().has_value());
  EXPECT_EQ(fb->depth_code, a->reference()->depth_code);
  EXPECT_TRUE(
      std::any_of(fb->depth_code.begin(), fb->depth_code.end(), [](uint16_t c) { return c != 0; }));
  EXPECT_EQ(fb->derived.pixels, fa->derived.pixels);
  StatusOr<EncodedFrame> next = b->encode(cams[2]);
  ASSERT_TRUE(next.ok());
  EXPECT_TRUE(next->depth_code.empty());  // one frame only
  // Asking changes nothing in the record: the same as an encoder that was not asked.
  auto c = std::move(Encoder::create(renderer, 64, 48, plain).value());
  ASSERT_TRUE(c->encode(cams[0]).ok());
  StatusOr<EncodedFrame> fc = c->encode(cams[1]);
  ASSERT_TRUE(fc.ok());
  EXPECT_EQ(fc->record, fb->record);
}

// serve without references in the background (VideoStreamEncoder::place_reference_ahead): the
// reference rendered for a view ahead predicts the frame after it, which carries the render's
// cost and its own depth for the preview; the frame that reaches the reference's camera shows
// the reference as it is.
TEST(ReferencesAhead, ReferencePlacedAheadPredictsTheNextFramesAndGivesTheirDepth) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 4, 2.0);
  VideoStreamConfig config;
  config.ibrac.max_angle = 20;
  config.ibrac.max_residual = 1.0;
  config.preview_spacing = 1.0;             // depth whenever the preview is a degree away
  config.video.codec = video::Codec::kVp9;  // the quickest encoder here
  auto enc = std::move(VideoStreamEncoder::create(renderer, 64, 48, config).value());
  StatusOr<VideoStreamFrame> f0 = enc->encode(cams[0]);
  ASSERT_TRUE(f0.ok());
  EXPECT_TRUE(f0->preview_depth);
  ASSERT_TRUE(enc->place_reference_ahead(cams[3]).ok());
  ASSERT_TRUE(enc->reference_camera().has_value());
  EXPECT_TRUE(*enc->reference_camera() == cams[3]);
  StatusOr<VideoStreamFrame> f1 = enc->encode(cams[1]);
  ASSERT_TRUE(f1.ok());
  EXPECT_EQ(f1->stats.type, FrameType::kPredicted);
  EXPECT_FALSE(f1->key);
  EXPECT_EQ(f1->rendered_fraction, 1.0);
  EXPECT_GT(f1->stats.rm_ms, 0.0);
  EXPECT_TRUE(f1->preview_depth);  // the frame's own depth: no frame shows the reference's camera
  StatusOr<VideoStreamFrame> f2 = enc->encode(cams[2]);
  ASSERT_TRUE(f2.ok());
  EXPECT_LT(f2->rendered_fraction, 0.5);
  EXPECT_FALSE(f2->preview_depth);  // no new reference, no depth asked for
  StatusOr<VideoStreamFrame> f3 = enc->encode(cams[3]);
  ASSERT_TRUE(f3.ok());
  EXPECT_TRUE(f3->preview_depth);  // shows the reference's camera: the reference's own depth
  ColorImage full;
  render_frame(*renderer, cams[3], &full, nullptr);
  EXPECT_EQ(f3->built.pixels, full.pixels);
}

}  // namespace
}  // namespace ibrac
