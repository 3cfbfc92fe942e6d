// Near-lossless coding (bitstream.md 5.5, issue 9): the quantizer's bound for every truth,
// prediction and near; the intra and residual models on random images (every channel within
// +-near, near = 0 exact, the decoder's image equal to the encoder's reconstruction); whole
// streams whose derived frames the decoder reproduces bit for bit; the `exact` rest frame; and
// the header fields a decoder must refuse.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "base/hash.h"
#include "decoder/crc32.h"
#include "decoder/decoder.h"
#include "decoder/intra_codec.h"
#include "decoder/near_quantizer.h"
#include "decoder/predicted_frame.h"
#include "decoder/range_coder.h"
#include "decoder/residual_codec.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/range_encoder.h"
#include "scene/camera_path.h"
#include "volume/volume_scene.h"

namespace ibrac {
namespace {

int max_channel_error(Rgb8 a, Rgb8 b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

TEST(NearQuantizer, EveryTruthAndPredictionReconstructsWithinNear) {
  for (int near = 0; near <= kMaxNear; ++near) {
    const NearQuantizer nq(near);
    for (int t = 0; t < 256; ++t)
      for (int p = 0; p < 256; ++p) {
        const int q = nq.quantize(t, p);
        ASSERT_GE(q, -(nq.range / 2)) << near << " " << t << " " << p;
        ASSERT_LE(q, (nq.range - 1) / 2) << near << " " << t << " " << p;
        const int v = nq.reconstruct(q, p);
        ASSERT_LE(std::abs(v - t), near) << near << " " << t << " " << p;
        if (near == 0) {
          // Version 1's lossless coding: the error modulo 256 in -128..127.
          ASSERT_EQ(q, wrap8(t - p));
          ASSERT_EQ(v, t);
        }
      }
  }
}

// A random image with smooth and noisy parts and some background (depth code 0) pixels, of
// which some are translucent (not the background color).
void random_reference(int w, int h, uint32_t seed, std::vector<uint16_t>* depth, ColorImage* color,
                      Rgb8 background) {
  std::mt19937 rng(seed);
  *color = ColorImage(w, h);
  depth->assign(static_cast<size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const bool bg = (x + y) % 7 == 0 || x < 3;
      const int noise = static_cast<int>(rng() % 9) - 4;
      Rgb8 c{static_cast<uint8_t>(clamp8(4 * x + noise)), static_cast<uint8_t>(clamp8(3 * y)),
             static_cast<uint8_t>(rng() % 256)};
      if (bg && rng() % 2) c = background;
      color->pixels[i] = c;
      (*depth)[i] = bg ? 0 : static_cast<uint16_t>(1 + 30 * x + y);
    }
}

TEST(NearLosslessIntra, RandomImagesDecodeToTheReconstructionWithinNear) {
  constexpr int kW = 37, kH = 23;
  const Rgb8 background{10, 20, 30};
  size_t lossless_bytes = 0;
  for (int near : {0, 1, 3, kMaxNear}) {
    std::vector<uint16_t> depth;
    ColorImage truth;
    random_reference(kW, kH, 5, &depth, &truth, background);
    std::vector<uint16_t> enc_depth = depth;
    ColorImage recon = truth;
    RangeEncoder enc;
    ASSERT_TRUE(code_intra(enc, kW, kH, 4095, enc_depth.data(), recon.pixels.data(), near));
    const std::vector<uint8_t> bytes = enc.finish();
    if (near == 0) lossless_bytes = bytes.size();
    if (near > 0) {
      EXPECT_LT(bytes.size(), lossless_bytes) << near;
    }
    for (size_t i = 0; i < depth.size(); ++i) {
      ASSERT_LE(max_channel_error(recon.pixels[i], truth.pixels[i]), near) << i;
      // Depth-0 pixels keep their exact color: background stays background (section 5.5).
      if (depth[i] == 0) {
        ASSERT_EQ(recon.pixels[i], truth.pixels[i]) << i;
      }
    }
    if (near == 0) {
      ASSERT_TRUE(recon.pixels == truth.pixels);
    }
    RangeDecoder dec(bytes.data(), bytes.size());
    std::vector<uint16_t> dec_depth(depth.size());
    ColorImage got(kW, kH);
    ASSERT_TRUE(code_intra(dec, kW, kH, 4095, dec_depth.data(), got.pixels.data(), near));
    EXPECT_FALSE(dec.failed());
    EXPECT_TRUE(dec_depth == depth);
    EXPECT_TRUE(got.pixels == recon.pixels) << near;
  }
}

TEST(NearLosslessResidual, RandomResidualsDecodeToTheReconstructionWithinNear) {
  constexpr int kW = 31, kH = 19;
  const Rgb8 background{0, 0, 0};
  for (int near : {0, 2, 7}) {
    std::vector<uint16_t> depth;
    ColorImage truth;
    random_reference(kW, kH, 9, &depth, &truth, background);
    // Every third pixel is a possible hit; the rest are known (as R_I predicted them: the
    // truth, off by a little).
    std::vector<uint32_t> hits;
    std::vector<Rgb8> hit_truth;
    std::vector<uint16_t> hit_depth;
    std::vector<Rgb8> extracted(truth.pixels.size());
    std::vector<uint8_t> known(truth.pixels.size(), 1), no_estimate(truth.pixels.size(), 0);
    std::vector<uint16_t> estimate(truth.pixels.size(), 0);
    for (uint32_t i = 0; i < truth.pixels.size(); ++i) {
      if (i % 3 == 1) {
        hits.push_back(i);
        hit_truth.push_back(truth.pixels[i]);
        hit_depth.push_back(depth[i]);
        known[i] = 0;
      } else {
        extracted[i] = truth.pixels[i];
        extracted[i].g = static_cast<uint8_t>(clamp8(extracted[i].g + 1));
      }
    }
    auto frame = [&](std::vector<Rgb8>* color, std::vector<uint8_t>* k,
                     std::vector<uint16_t>* codes) {
      ResidualFrame f;
      f.width = kW;
      f.height = kH;
      f.background = background;
      f.color = color;
      f.known = k;
      f.has_estimate = &no_estimate;
      f.estimate_depth_code = &estimate;
      f.depth_code = codes;
      f.max_depth_code = 4095;
      return f;
    };
    std::vector<Rgb8> enc_color = extracted;
    std::vector<uint8_t> enc_known = known;
    std::vector<uint16_t> enc_codes(depth.size(), 0);
    for (size_t i = 0; i < depth.size(); ++i)
      if (known[i]) enc_codes[i] = depth[i];
    std::vector<Rgb8> dec_color = extracted;
    std::vector<uint8_t> dec_known = known;
    std::vector<uint16_t> dec_codes = enc_codes;
    ResidualFrame ef = frame(&enc_color, &enc_known, &enc_codes);
    RangeEncoder enc;
    ASSERT_TRUE(code_residual(enc, ef, hits, hit_truth, hit_depth, near));
    const std::vector<uint8_t> bytes = enc.finish();
    for (size_t k = 0; k < hits.size(); ++k) {
      ASSERT_LE(max_channel_error(enc_color[hits[k]], hit_truth[k]), near) << k;
      ASSERT_EQ(enc_codes[hits[k]], hit_depth[k]) << k;  // depth stays exact
    }
    ResidualFrame df = frame(&dec_color, &dec_known, &dec_codes);
    RangeDecoder dec(bytes.data(), bytes.size());
    ASSERT_TRUE(code_residual(dec, df, hits, {}, {}, near));
    EXPECT_FALSE(dec.failed());
    EXPECT_TRUE(dec_color == enc_color) << near;
    EXPECT_TRUE(dec_codes == enc_codes) << near;
  }
}

struct NearCase {
  const char* scene;
  bool derived;
  int near;
};

void PrintTo(const NearCase& c, std::ostream* os) {
  *os << c.scene << (c.derived ? " derived" : "") << " near " << c.near;
}

class NearRoundTrip : public ::testing::TestWithParam<NearCase> {};

// The decoder's frames are the encoder's derived frames bit for bit, and the I-frames' colors are
// within +-near of R_M's full render (the reference both sides keep is the reconstruction).
TEST_P(NearRoundTrip, DecoderReproducesEveryDerivedFrame) {
  const NearCase c = GetParam();
  auto renderer = testing::coarse_builtin(c.scene);
  constexpr int kW = 64, kH = 48;
  PathSpec spec;
  spec.frames = 6;
  spec.step_degrees = 3;
  auto cameras = make_camera_path(spec, renderer->bounds(), kW, kH);
  ASSERT_TRUE(cameras.ok());
  EncoderConfig cfg;
  cfg.derived_references = c.derived;
  cfg.max_residual = 0.5;
  cfg.max_angle = 0;
  cfg.iframe_interval = 4;
  cfg.near = c.near;
  auto enc = Encoder::create(renderer, kW, kH, cfg);
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  EXPECT_EQ((*enc)->header().near, c.near);
  Decoder dec(DecoderOptions{2});
  ASSERT_TRUE(dec.set_sequence_header((*enc)->sequence_header()).ok());
  int differing = 0;
  for (const Camera& cam : *cameras) {
    auto frame = (*enc)->encode(cam);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    DecodedFrame out;
    const Status s = dec.decode_frame(frame->record, 0, &out);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(hex64(frame_hash(out.color)), hex64(frame_hash(frame->derived)))
        << "frame " << out.frame_number;
    if (out.type == FrameType::kIntra) {
      const Reference full = render_reference(*renderer, cam, walk_params_of((*enc)->header()), 0);
      for (size_t i = 0; i < full.color.pixels.size(); ++i) {
        const int e = max_channel_error(full.color.pixels[i], out.color.pixels[i]);
        ASSERT_LE(e, c.near) << "pixel " << i;
        differing += e > 0;
      }
    }
  }
  EXPECT_GT(differing, 0);  // the quantizer did something
}

INSTANTIATE_TEST_SUITE_P(BuiltinScenes, NearRoundTrip,
                         ::testing::Values(NearCase{"mesh", false, 2}, NearCase{"mesh", true, 3},
                                           NearCase{"volume", false, 1},
                                           NearCase{"volume", true, 4}),
                         [](const ::testing::TestParamInfo<NearCase>& i) {
                           return std::string(i.param.scene) + (i.param.derived ? "_derived" : "") +
                                  "_near" + std::to_string(i.param.near);
                         });

TEST(NearLossless, RestFrameIsExactWhateverNear) {
  auto renderer = testing::coarse_builtin("volume");
  constexpr int kW = 48, kH = 40;
  PathSpec spec;
  spec.frames = 2;
  auto cameras = make_camera_path(spec, renderer->bounds(), kW, kH);
  EncoderConfig cfg;
  cfg.near = 3;
  auto enc = Encoder::create(renderer, kW, kH, cfg);
  Decoder dec;
  ASSERT_TRUE(dec.set_sequence_header((*enc)->sequence_header()).ok());
  auto moving = (*enc)->encode((*cameras)[0]);
  auto rest = (*enc)->encode_rest((*cameras)[1], nullptr);
  ASSERT_TRUE(moving.ok() && rest.ok());
  DecodedFrame a, b;
  ASSERT_TRUE(dec.decode_frame(moving->record, 0, &a).ok());
  ASSERT_TRUE(dec.decode_frame(rest->record, 0, &b).ok());
  EXPECT_EQ(moving->record[5] & 4, 0);  // flags: not exact
  EXPECT_EQ(rest->record[5] & 4, 4);    // flags: exact (section 3.1)
  const Reference full =
      render_reference(*renderer, (*cameras)[1], walk_params_of((*enc)->header()), 0);
  EXPECT_TRUE(b.color.pixels == full.color.pixels);
  EXPECT_TRUE(b.color.pixels == rest->derived.pixels);
  EXPECT_TRUE(a.color.pixels == moving->derived.pixels);
}

std::vector<uint8_t> with_crc(std::vector<uint8_t> b) {
  const uint32_t c = crc32(b.data(), 76);
  for (int i = 0; i < 4; ++i) b[76 + i] = static_cast<uint8_t>(c >> (8 * i));
  return b;
}

TEST(NearLossless, HeaderNearIsCheckedAndReservedInVersion1) {
  SequenceHeader h;
  h.width = 8;
  h.height = 8;
  h.bounds = Aabb{{0, 0, 0}, {1, 1, 1}};
  h.tolerance = 0.05;
  h.depth_bits = 12;
  h.near = 5;
  SequenceHeader got;
  ASSERT_TRUE(parse_sequence_header(write_sequence_header(h), &got).ok());
  EXPECT_EQ(got.version, 2);
  EXPECT_EQ(got.near, 5);
  std::vector<uint8_t> b = write_sequence_header(h);
  b[74] = kMaxNear + 1;
  Status s = parse_sequence_header(with_crc(b), &got);
  EXPECT_EQ(s.code(), StatusCode::kLimit) << s.message();
  EXPECT_NE(s.message().find("near 17 at byte 74"), std::string::npos) << s.message();
  b[4] = 1;  // version 1: byte 74 is reserved
  b[74] = 1;
  s = parse_sequence_header(with_crc(b), &got);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt) << s.message();
  EXPECT_NE(s.message().find("reserved"), std::string::npos) << s.message();
  b[74] = 0;
  ASSERT_TRUE(parse_sequence_header(with_crc(b), &got).ok());
  EXPECT_EQ(got.version, 1);
  EXPECT_EQ(got.near, 0);

  // Version 1 frame records must not set the exact flag.
  FrameHeader fh;
  fh.type = FrameType::kIntra;
  fh.exact = true;
  fh.store = true;
  fh.store_slot = 0;
  fh.camera = look_at({0.5, 0.5, 3}, {0.5, 0.5, 0.5}, {0, 1, 0}, 8, 8, 8);
  const std::vector<uint8_t> payload(8, 0);
  const std::vector<uint8_t> record = write_frame_record(fh, payload);
  FrameHeader parsed;
  s = parse_frame_record(record, 80, got, &parsed);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt) << s.message();
  EXPECT_NE(s.message().find("reserved flag"), std::string::npos) << s.message();
  SequenceHeader v2 = got;
  v2.version = 2;
  ASSERT_TRUE(parse_frame_record(record, 80, v2, &parsed).ok());
  EXPECT_TRUE(parsed.exact);
}

}  // namespace
}  // namespace ibrac
