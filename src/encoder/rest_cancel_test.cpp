// Rest frames (a server's optional lossless full render) stop when asked and leave the encoder
// exactly as it was: the stream that follows is the one an encoder that never tried would write.
#include <gtest/gtest.h>

#include <atomic>

#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/video_stream_encoder.h"
#include "render/model_renderer.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

std::vector<Camera> path(const ModelRenderer& r, int frames) {
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = 2.0;
  return *make_camera_path(spec, r.bounds(), 64, 48);
}

TEST(RestFrame, RenderFrameStopsWhenCancelled) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const Camera cam = path(*renderer, 1)[0];
  ColorImage color;
  std::atomic<bool> cancel{true};
  EXPECT_FALSE(render_frame(*renderer, cam, &color, nullptr, &cancel));
  cancel = false;
  EXPECT_TRUE(render_frame(*renderer, cam, &color, nullptr, &cancel));
  ColorImage plain;
  render_frame(*renderer, cam, &plain, nullptr);
  EXPECT_EQ(color.pixels, plain.pixels);
}

TEST(RestFrame, CancelledIbracRestLeavesTheStreamUnchanged) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const std::vector<Camera> cams = path(*renderer, 4);
  auto a = std::move(Encoder::create(renderer, 64, 48, {}).value());
  auto b = std::move(Encoder::create(renderer, 64, 48, {}).value());
  std::atomic<bool> cancel{true};
  for (size_t i = 0; i < cams.size(); ++i) {
    if (i == 2) {
      StatusOr<EncodedFrame> rest = a->encode_rest(cams[i], &cancel);
      ASSERT_FALSE(rest.ok());
      EXPECT_EQ(rest.status().code(), StatusCode::kCancelled);
    }
    EXPECT_EQ(a->encode(cams[i])->record, b->encode(cams[i])->record) << "frame " << i;
  }
  // Not cancelled: an I-frame, exactly what a forced I-frame is.
  std::atomic<bool> go{false};
  StatusOr<EncodedFrame> rest = a->encode_rest(cams[3], &go);
  ASSERT_TRUE(rest.ok()) << rest.status().message();
  EXPECT_EQ(rest->stats.type, FrameType::kIntra);
  EXPECT_EQ(rest->record, b->encode(cams[3], true)->record);
}

TEST(RestFrame, CancelledVideoRestLeavesTheStreamUnchanged) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const std::vector<Camera> cams = path(*renderer, 4);
  VideoStreamConfig config;
  config.video.codec = video::Codec::kVp9;  // the quickest encoder here; the logic is shared
  auto a = std::move(VideoStreamEncoder::create(renderer, 64, 48, config).value());
  auto b = std::move(VideoStreamEncoder::create(renderer, 64, 48, config).value());
  std::atomic<bool> cancel{true};
  for (size_t i = 0; i < cams.size(); ++i) {
    if (i == 1) {
      StatusOr<VideoStreamFrame> rest = a->encode_rest(cams[i], &cancel);
      ASSERT_FALSE(rest.ok());
      EXPECT_EQ(rest.status().code(), StatusCode::kCancelled);
    }
    StatusOr<VideoStreamFrame> fa = a->encode(cams[i]), fb = b->encode(cams[i]);
    ASSERT_TRUE(fa.ok() && fb.ok());
    EXPECT_EQ(fa->records, fb->records) << "frame " << i;
  }
}

}  // namespace
}  // namespace ibrac
