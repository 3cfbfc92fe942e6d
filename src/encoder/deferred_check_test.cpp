// VideoStreamEncoder's check after the packet (set_deferred_check, docs/protocol.md 3.7): the
// same packets and the same hashes as the check before it, and the decoder kept in step when a
// check is skipped.
#include <gtest/gtest.h>

#include "encoder/codec_test_util.h"
#include "encoder/video_stream_encoder.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

std::vector<Camera> orbit(const ModelRenderer& r, int frames) {
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = 3.0;
  return *make_camera_path(spec, r.bounds(), 64, 48);
}

std::unique_ptr<VideoStreamEncoder> make(std::shared_ptr<const ModelRenderer> r, bool rgb) {
  VideoStreamConfig config;
  config.video.codec = video::Codec::kVp9;  // the quickest encoder here
  config.shown_rgb = rgb;
  return std::move(VideoStreamEncoder::create(std::move(r), 64, 48, config).value());
}

TEST(VideoDeferredCheck, SameBytesAndHashesAsTheCheckBeforeTheSend) {
  std::shared_ptr<const ModelRenderer> r = make_builtin_mesh(testing::fast_settings().mesh);
  const std::vector<Camera> cams = orbit(*r, 6);
  auto now = make(r, true), later = make(r, false);
  later->set_deferred_check(true);
  EXPECT_FALSE(later->finish_check().ok());  // nothing encoded yet
  for (size_t f = 0; f < cams.size(); ++f) {
    StatusOr<VideoStreamFrame> a = now->encode(cams[f]);
    StatusOr<VideoStreamFrame> b = later->encode(cams[f]);
    ASSERT_TRUE(a.ok() && b.ok()) << f;
    EXPECT_FALSE(a->check_pending);
    EXPECT_EQ(a->shown.pixels.size(), 64u * 48u);  // the CLI's PSNR picture
    EXPECT_TRUE(b->check_pending);
    EXPECT_EQ(b->hash, 0u);
    EXPECT_TRUE(b->shown.pixels.empty());
    EXPECT_EQ(a->records, b->records) << f;
    // Frame 3's check is skipped: frame 4's encode decodes its packet first, so frame 4 still
    // hashes as the decoder of a client that saw every packet.
    if (f == 3) continue;
    StatusOr<VideoStreamEncoder::Check> c = later->finish_check();
    ASSERT_TRUE(c.ok()) << c.status().message();
    EXPECT_EQ(c->hash, a->hash) << f;
    EXPECT_FALSE(later->finish_check().ok()) << "one check per frame";
  }
}

}  // namespace
}  // namespace ibrac
