// View-dependent pixels (docs/bitstream.md 5.6, 6.8): the plane's coding both ways, R_I's
// rule on a synthetic reference, and a stream of a mirror scene decoded as the encoder made it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "decoder/decoder.h"
#include "decoder/multi_reference.h"
#include "decoder/range_coder.h"
#include "decoder/synthetic_reference_test_util.h"
#include "decoder/view_dependent.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/range_encoder.h"

namespace ibrac {
namespace {

using testing::must;

constexpr int kSize = 48;
constexpr double kFocal = 48;
constexpr int kDepthBits = 12;
const Rgb8 kBackground{10, 10, 10};

WalkParams params() {
  return {Aabb{{-1.5, -1.5, -1.0}, {1.5, 1.5, 1.0}}, 0.05, kBackground, kDepthBits};
}

Camera camera_at(double x) {
  return look_at({x, 0, 4}, {0, 0, 0}, {0, 1, 0}, kFocal, kSize, kSize);
}

// The plane z = 0 over |x|, |y| <= 1.2, colored by position; pixels over x in [0.1, 0.4] are
// marked view-dependent when `mark`.
Reference plane_reference(const Camera& cam, bool mark) {
  return testing::synthetic_reference(
      cam, params(),
      [&](int x, int y) -> std::optional<testing::SurfaceSample> {
        const Vec3 d = cam.pixel_ray(x, y);
        const double t = -cam.position.z / d.z;
        const Vec3 q = cam.position + d * t;
        if (std::fabs(q.x) > 1.2 || std::fabs(q.y) > 1.2) return std::nullopt;
        return testing::SurfaceSample{
            t,
            {static_cast<uint8_t>(128 + 90 * q.x), static_cast<uint8_t>(128 + 90 * q.y), 90},
            mark && q.x >= 0.1 && q.x <= 0.4};
      },
      true);
}

Extraction extract_from(const Reference& ref, const Camera& cam) {
  Extraction ex;
  const Reference* refs[1] = {&ref};
  extract_multi(refs, params(), cam, RowRunner(1), &ex);
  return ex;
}

// 6.8: the definite hits whose estimate lands next to a marked pixel become possible hits with
// their estimate, and only those; the reference's own view is untouched (6.0).
TEST(ViewDependent, DefiniteHitsOverMarkedPixelsBecomePossibleHits) {
  const Camera ref_cam = camera_at(0.0), cam = camera_at(0.15);
  const Reference plain = plane_reference(ref_cam, false);
  const Reference marked = plane_reference(ref_cam, true);
  const Extraction a = extract_from(plain, cam), b = extract_from(marked, cam);
  const ReferenceProjection proj(ref_cam);
  int turned = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const size_t i = static_cast<size_t>(y) * kSize + x;
      if (a.cls[i] != PixelClass::kDefiniteHit) {
        EXPECT_EQ(b.cls[i], a.cls[i]) << x << "," << y;
        continue;
      }
      // Where the hit's point lies on the plane decides, with a pixel's margin either side.
      const Vec3 q = cam.position + cam.pixel_ray(x, y) * a.depth[i];
      const bool near_mark = view_dependent_hit(marked, proj, cam, x, y, a.depth[i]);
      EXPECT_EQ(b.cls[i], near_mark ? PixelClass::kPossibleHit : PixelClass::kDefiniteHit)
          << x << "," << y;
      if (q.x > 0.2 && q.x < 0.3) {
        EXPECT_TRUE(near_mark) << x << "," << y;
      }
      if (q.x < 0.0 || q.x > 0.5) {
        EXPECT_FALSE(near_mark) << x << "," << y;
      }
      if (near_mark) {
        ++turned;
        EXPECT_EQ(b.reason[i], PossibleReason::kViewDependent);
        EXPECT_TRUE(b.has_estimate[i]);
        EXPECT_EQ(b.color.pixels[i], a.color.pixels[i]) << "the estimate is kept";
      }
    }
  EXPECT_GT(turned, 100);  // a band about 5 pixels wide down the plane's 29 rows
  EXPECT_EQ(b.possible_hits.size(), a.possible_hits.size() + static_cast<size_t>(turned));
  const Extraction own = extract_from(marked, ref_cam);
  for (PixelClass c : own.cls) EXPECT_NE(c, PixelClass::kPossibleHit);
}

// 5.6: both planes decode to what was coded, and cost far less than a bit per marked region's
// pixel; background pixels carry no flag.
TEST(ViewDependent, PlanesRoundTrip) {
  const Reference ref = plane_reference(camera_at(0.0), true);
  std::vector<uint8_t> flags = ref.view_dependent;
  RangeEncoder enc;
  code_view_flags(enc, kSize, kSize, ref.depth_code.data(), flags.data());
  const std::vector<uint32_t> some = {3, 100, 101, 500, 901, 1200, 1201, 2000};
  std::vector<uint8_t> residual_flags(flags.size(), 0);
  for (uint32_t i : some) residual_flags[i] = static_cast<uint8_t>(i % 3 == 0);
  std::vector<uint8_t> residual_in = residual_flags;
  code_residual_view_flags(enc, kSize, some, ref.depth_code.data(), residual_in.data());
  const std::vector<uint8_t> bytes = enc.finish();
  EXPECT_LT(bytes.size(), 64u);

  RangeDecoder dec(bytes.data(), bytes.size());
  std::vector<uint8_t> got(flags.size(), 0), got_residual(flags.size(), 0);
  code_view_flags(dec, kSize, kSize, ref.depth_code.data(), got.data());
  code_residual_view_flags(dec, kSize, some, ref.depth_code.data(), got_residual.data());
  EXPECT_FALSE(dec.failed());
  EXPECT_EQ(got, ref.view_dependent);
  for (size_t i = 0; i < flags.size(); ++i) {
    const bool listed = std::find(some.begin(), some.end(), i) != some.end();
    const uint8_t want = listed && ref.depth_code[i] != 0 ? residual_flags[i] : 0;
    ASSERT_EQ(got_residual[i], want) << i;
  }
  // Truncated: the decoder notices.
  RangeDecoder short_dec(bytes.data(), bytes.size() / 2);
  std::vector<uint8_t> lost(flags.size(), 0);
  code_view_flags(short_dec, kSize, kSize, ref.depth_code.data(), lost.data());
  code_residual_view_flags(short_dec, kSize, some, ref.depth_code.data(), lost.data());
  EXPECT_TRUE(short_dec.failed() || lost != got);
}

// A red sphere over a mirror: the reflection is marked, the stream says so (flag bit 3), the
// P-frames render the marked pixels, and the decoder derives exactly the encoder's frames, also
// with derived references (whose planes come from the residual). Without marks, fewer pixels
// are rendered.
TEST(ViewDependent, MirrorSceneStreamsDecodeAsEncoded) {
  MeshScene scene = testing::mirror_sphere_scene();
  for (bool derived : {false, true}) {
    size_t possible[2] = {0, 0};
    for (int marked = 0; marked < 2; ++marked) {
      MeshSettings ms = testing::fast_settings().mesh;
      ms.max_bounces = 1;
      ms.view_dependent_threshold = marked ? 0.05 : 0.0;
      auto renderer = must(make_mesh_renderer(scene, ms));
      EncoderConfig cfg;
      cfg.threads = 1;
      cfg.max_angle = 0;
      cfg.max_residual = 1;
      cfg.derived_references = derived;
      auto enc = std::move(Encoder::create(renderer, 64, 48, cfg).value());
      Decoder dec;
      ASSERT_TRUE(dec.set_sequence_header(enc->sequence_header()).ok());
      for (int f = 0; f < 4; ++f) {
        const Camera cam =
            look_at(Vec3(0.3 * f, 1.6, 3.0), Vec3(0, 0.3, 0), Vec3(0, 1, 0), 60, 64, 48);
        StatusOr<EncodedFrame> e = enc->encode(cam);
        ASSERT_TRUE(e.ok());
        const uint8_t flags = e->record[5];
        EXPECT_EQ((flags & 8) != 0, marked && (f == 0 || derived))
            << "frame " << f << " flags " << int{flags};
        if (f > 0) {
          possible[marked] += e->stats.residual_pixels;
          EXPECT_EQ(e->stats.reason_count(PossibleReason::kViewDependent) > 0, marked == 1) << f;
        }
        DecodedFrame d;
        const Status s = dec.decode_frame(e->record, 0, &d);
        ASSERT_TRUE(s.ok()) << s.message();
        ASSERT_EQ(d.color.pixels, e->derived.pixels) << "frame " << f << " derived " << derived;
      }
    }
    EXPECT_GT(possible[1], possible[0]) << derived;
  }
}

}  // namespace
}  // namespace ibrac
