// References placed ahead (references_ahead.h): the planner's windows, and the video encoder
// that renders a reference before the frames it serves.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace ibrac
