// The reference policy (issue 3, requirement 5): a new I-frame when the residual fraction passes
// --max-residual, when the view turns past --max-angle, or every --iframe-interval frames.
#include <gtest/gtest.h>

#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

std::string types_of(EncoderConfig cfg, double step, int frames) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = step;
  auto cams = make_camera_path(spec, renderer->bounds(), 64, 48);
  auto enc = Encoder::create(renderer, 64, 48, cfg);
  std::string types;
  for (const Camera& c : *cams)
    types += (*enc)->encode(c)->stats.type == FrameType::kIntra ? 'I' : 'P';
  return types;
}

TEST(ReferencePolicy, IFrameIntervalCountsFrames) {
  EncoderConfig cfg;
  cfg.max_angle = 0;
  cfg.max_residual = 1.0;
  cfg.iframe_interval = 3;
  EXPECT_EQ(types_of(cfg, 2.0, 8), "IPPIPPIP");
}

TEST(ReferencePolicy, MaxAngleFollowsTheCamera) {
  EncoderConfig cfg;
  cfg.max_angle = 6.5;
  cfg.max_residual = 1.0;
  EXPECT_EQ(types_of(cfg, 2.0, 9), "IPPPIPPPI");
  EXPECT_NEAR(view_change_degrees(look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 100, 8, 8),
                                  look_at({5, 0, 0}, {0, 0, 0}, {0, 1, 0}, 100, 8, 8), {0, 0, 0}),
              90.0, 1e-9);
}

TEST(ReferencePolicy, MaxResidualStartsANewReference) {
  EncoderConfig cfg;
  cfg.max_angle = 0;
  cfg.max_residual = 1.0;
  const std::string never = types_of(cfg, 4.0, 8);
  EXPECT_EQ(never, "IPPPPPPP");
  cfg.max_residual = 0.04;  // the residual grows as the camera turns away
  const std::string often = types_of(cfg, 4.0, 8);
  // 2.3%, 3.5%, then 4.8% > 4%: the fourth frame starts a new reference, and so on.
  EXPECT_EQ(often, "IPPIPPIP");
}

}  // namespace
}  // namespace ibrac
