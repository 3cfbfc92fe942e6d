// The video adapter: the BT.709 conversion, and for each codec the low-delay contract (one
// packet per frame at once, key frames on request), decoding within a PSNR bound, recovery after
// a damaged packet at the next key frame, size limits, and files ffprobe reads back.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "base/hash.h"
#include "imageio/psnr.h"
#include "video/i420.h"
#include "video/video_decoder.h"
#include "video/video_encoder.h"
#include "video/video_file_writer.h"

namespace ibrac::video {
namespace {

// A smooth picture that moves with `t`: something a codec can code well at a small size.
ColorImage test_picture(int w, int h, int t) {
  ColorImage img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double cx = x - w / 2.0 - t, cy = y - h / 2.0;
      const bool disc = cx * cx + cy * cy < (h / 3.0) * (h / 3.0);
      img.at(x, y) = disc ? Rgb8{static_cast<uint8_t>(200 - y), static_cast<uint8_t>(60 + x),
                                 static_cast<uint8_t>(90)}
                          : Rgb8{static_cast<uint8_t>(20 + x / 2), static_cast<uint8_t>(30),
                                 static_cast<uint8_t>(40 + y)};
    }
  return img;
}

ColorImage to_rgb(const I420Image& yuv) {
  ColorImage out;
  i420_to_rgb(yuv, &out);
  return out;
}

TEST(I420, LimitedRangeEndsAndGrey) {
  ColorImage img(3, 1);
  img.pixels = {Rgb8{0, 0, 0}, Rgb8{255, 255, 255}, Rgb8{128, 128, 128}};
  I420Image yuv;
  rgb_to_i420(img, &yuv);
  ASSERT_EQ(yuv.y.size(), 3u);
  ASSERT_EQ(yuv.u.size(), 2u);  // (3 + 1) / 2 by (1 + 1) / 2
  EXPECT_EQ(yuv.y[0], 16);
  EXPECT_EQ(yuv.y[1], 235);
  EXPECT_EQ(yuv.u[0], 128);  // black and white average to grey: no colour
  EXPECT_EQ(yuv.v[0], 128);
  EXPECT_EQ(yuv.u[1], 128);
  const ColorImage back = to_rgb(yuv);
  EXPECT_EQ(back.pixels[0], (Rgb8{0, 0, 0}));
  EXPECT_EQ(back.pixels[1], (Rgb8{255, 255, 255}));
  EXPECT_EQ(back.pixels[2], (Rgb8{128, 128, 128}));
}

TEST(I420, SaturatedColoursStayInLimitedRange) {
  ColorImage img(2, 2);
  img.pixels = {Rgb8{255, 0, 0}, Rgb8{255, 0, 0}, Rgb8{255, 0, 0}, Rgb8{255, 0, 0}};
  I420Image yuv;
  rgb_to_i420(img, &yuv);
  // BT.709 red: Y' 63, Cb 102, Cr 240.
  EXPECT_EQ(yuv.y[0], 63);
  EXPECT_EQ(yuv.u[0], 102);
  EXPECT_EQ(yuv.v[0], 240);
  const ColorImage back = to_rgb(yuv);
  EXPECT_NEAR(back.pixels[0].r, 255, 1);
  EXPECT_NEAR(back.pixels[0].g, 0, 1);
  EXPECT_NEAR(back.pixels[0].b, 0, 1);
}

TEST(I420, RoundTripIsCloseOnOddSizes) {
  const ColorImage img = test_picture(37, 23, 0);
  I420Image yuv;
  rgb_to_i420(img, &yuv);
  EXPECT_EQ(yuv.chroma_width(), 19);
  EXPECT_EQ(yuv.chroma_height(), 12);
  EXPECT_GT(psnr_rgb(to_rgb(yuv), img), 30.0);
}

// The fast conversions against their plain twin, byte for byte: random pixels (the extremes of
// the clamps included) on even, odd and one-pixel sizes, and widths around the AVX2 kernel's
// steps (4 blocks, and the 32 bytes it reads).
TEST(I420, FastConversionMatchesThePlainOne) {
  uint32_t seed = 12345;
  const auto next = [&seed] {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<uint8_t>(seed >> 24);
  };
  for (const auto& [w, h] : {std::pair{1, 1},
                             {2, 2},
                             {1, 5},
                             {5, 1},
                             {7, 3},
                             {10, 2},
                             {11, 3},
                             {12, 4},
                             {13, 2},
                             {19, 5},
                             {21, 2},
                             {64, 48},
                             {65, 49},
                             {512, 6}}) {
    ColorImage img(w, h);
    for (Rgb8& p : img.pixels) p = Rgb8{next(), next(), next()};
    img.pixels[0] = Rgb8{255, 255, 255};
    img.pixels.back() = Rgb8{0, 255, 0};
    // Extreme blocks where the kernel works: chroma at both ends of the clamps.
    if (w >= 4 && h >= 2)
      for (int x = 0; x < 4; ++x)
        for (int y = 0; y < 2; ++y) img.at(x, y) = x < 2 ? Rgb8{255, 0, 255} : Rgb8{0, 255, 0};
    I420Image plain, scalar, avx2, chosen;
    rgb_to_i420_plain(img, &plain);
    rgb_to_i420_scalar(img, &scalar);
    rgb_to_i420(img, &chosen);
    const bool has_avx2 = rgb_to_i420_avx2(img, &avx2);
    for (const I420Image* fast : {&scalar, &chosen, has_avx2 ? &avx2 : &scalar}) {
      EXPECT_EQ(fast->y, plain.y) << w << "x" << h;
      EXPECT_EQ(fast->u, plain.u) << w << "x" << h;
      EXPECT_EQ(fast->v, plain.v) << w << "x" << h;
    }
  }
}

TEST(I420, HashIsFnvOverPackedPlanes) {
  I420Image yuv;
  rgb_to_i420(test_picture(5, 3, 0), &yuv);
  std::vector<uint8_t> all = yuv.y;
  all.insert(all.end(), yuv.u.begin(), yuv.u.end());
  all.insert(all.end(), yuv.v.begin(), yuv.v.end());
  EXPECT_EQ(i420_hash(yuv), fnv1a64(all.data(), all.size()));
  yuv.v.back() ^= 1;
  EXPECT_NE(i420_hash(yuv), fnv1a64(all.data(), all.size()));
}

TEST(VideoCodec, NamesAndCodecStrings) {
  EXPECT_EQ(*parse_codec("av1"), Codec::kAv1);
  EXPECT_EQ(*parse_codec("h264"), Codec::kH264);
  EXPECT_FALSE(parse_codec("hevc").ok());
  EXPECT_STREQ(codec_name(Codec::kVp9), "vp9");
  // Level 2.1 (seq_level_idx 1): what libaom itself writes for 512x512 (ffprobe says level 1).
  EXPECT_EQ(webcodecs_codec_string(Codec::kAv1, 512, 512), "av01.0.01M.08");
  EXPECT_EQ(webcodecs_codec_string(Codec::kAv1, 1280, 720), "av01.0.05M.08");
  EXPECT_EQ(webcodecs_codec_string(Codec::kVp9, 512, 512), "vp09.00.30.08");
  EXPECT_EQ(webcodecs_codec_string(Codec::kH264, 512, 512), "avc1.64001e");
  EXPECT_EQ(webcodecs_codec_string(Codec::kH264, 1920, 1080), "avc1.640028");
}

class EachCodec : public ::testing::TestWithParam<Codec> {};

constexpr int kW = 64, kH = 48;

std::unique_ptr<VideoEncoder> make_encoder(Codec codec) {
  VideoEncoderConfig cfg;
  cfg.codec = codec;
  cfg.width = kW;
  cfg.height = kH;
  cfg.threads = 1;
  auto enc = VideoEncoder::create(cfg);
  EXPECT_TRUE(enc.ok()) << enc.status().message();
  return enc.ok() ? std::move(enc).value() : nullptr;
}

TEST_P(EachCodec, OnePacketPerFrameKeyOnRequestDecodesClose) {
  auto enc = make_encoder(GetParam());
  ASSERT_TRUE(enc);
  auto dec = VideoDecoder::create(GetParam(), kW, kH);
  ASSERT_TRUE(dec.ok()) << dec.status().message();
  for (int t = 0; t < 6; ++t) {
    const ColorImage img = test_picture(kW, kH, t);
    auto pkt = enc->encode(img, t == 4);
    ASSERT_TRUE(pkt.ok()) << pkt.status().message();
    EXPECT_FALSE(pkt->data.empty());
    EXPECT_EQ(pkt->key, t == 0 || t == 4) << "frame " << t;
    auto pic = (*dec)->decode(pkt->data);
    ASSERT_TRUE(pic.ok()) << pic.status().message();
    EXPECT_EQ(pic->width, kW);
    EXPECT_GT(psnr_rgb(to_rgb(*pic), img), 28.0) << "frame " << t;
  }
  EXPECT_FALSE(enc->encode(test_picture(kW + 2, kH, 0), false).ok());
}

TEST_P(EachCodec, DamagedPacketIsAnErrorAndTheNextKeyFrameRecovers) {
  auto enc = make_encoder(GetParam());
  ASSERT_TRUE(enc);
  auto dec = VideoDecoder::create(GetParam(), kW, kH);
  ASSERT_TRUE(dec.ok());
  std::vector<Packet> packets;
  for (int t = 0; t < 5; ++t) packets.push_back(*enc->encode(test_picture(kW, kH, t), t == 3));
  ASSERT_TRUE((*dec)->decode(packets[0].data).ok());
  // Truncated to a few bytes: the codec cannot make a picture of it.
  std::vector<uint8_t> cut(packets[1].data.begin(), packets[1].data.begin() + 3);
  const auto bad = (*dec)->decode(cut);
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kCorrupt) << bad.status().message();
  // Until a key frame, pictures that depend on what was lost are refused.
  EXPECT_FALSE((*dec)->decode(packets[2].data).ok());
  auto key = (*dec)->decode(packets[3].data);
  ASSERT_TRUE(key.ok()) << key.status().message();
  EXPECT_GT(psnr_rgb(to_rgb(*key), test_picture(kW, kH, 3)), 28.0);
  EXPECT_TRUE((*dec)->decode(packets[4].data).ok());
  EXPECT_FALSE((*dec)->decode({}).ok());
  // A packet lost before the decoder (a damaged record): the same wait for a key frame.
  auto again = VideoDecoder::create(GetParam(), kW, kH);
  ASSERT_TRUE((*again)->decode(packets[0].data).ok());
  (*again)->packet_lost();
  EXPECT_FALSE((*again)->decode(packets[2].data).ok());
  EXPECT_TRUE((*again)->decode(packets[3].data).ok());
}

TEST_P(EachCodec, SameInputSameBytesAndHashes) {
  auto a = make_encoder(GetParam());
  auto b = make_encoder(GetParam());
  ASSERT_TRUE(a && b);
  auto da = VideoDecoder::create(GetParam(), kW, kH);
  auto db = VideoDecoder::create(GetParam(), kW, kH);
  for (int t = 0; t < 3; ++t) {
    const auto pa = a->encode(test_picture(kW, kH, t), false);
    const auto pb = b->encode(test_picture(kW, kH, t), false);
    ASSERT_TRUE(pa.ok() && pb.ok());
    EXPECT_EQ(pa->data, pb->data);
    EXPECT_EQ(i420_hash(*(*da)->decode(pa->data)), i420_hash(*(*db)->decode(pb->data)));
  }
}

TEST_P(EachCodec, RefusesOutOfLimitSizes) {
  VideoEncoderConfig cfg;
  cfg.codec = GetParam();
  cfg.width = 9000;
  cfg.height = 16;
  EXPECT_EQ(VideoEncoder::create(cfg).status().code(), StatusCode::kLimit);
  cfg.width = 8192;
  cfg.height = 8192;
  EXPECT_EQ(VideoEncoder::create(cfg).status().code(), StatusCode::kLimit);
  EXPECT_EQ(VideoDecoder::create(GetParam(), 0, 16).status().code(), StatusCode::kLimit);
  cfg.width = kW;
  cfg.height = kH;
  cfg.crf = 99;
  EXPECT_EQ(VideoEncoder::create(cfg).status().code(), StatusCode::kInvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(Codecs, EachCodec,
                         ::testing::Values(Codec::kAv1, Codec::kVp9, Codec::kH264),
                         [](const auto& info) { return std::string(codec_name(info.param)); });

TEST(VideoCodec, H264NeedsEvenSizes) {
  VideoEncoderConfig cfg;
  cfg.codec = Codec::kH264;
  cfg.width = 63;
  cfg.height = 48;
  EXPECT_EQ(VideoEncoder::create(cfg).status().code(), StatusCode::kInvalidArgument);
  cfg.codec = Codec::kAv1;  // AV1 and VP9 take odd sizes
  EXPECT_TRUE(VideoEncoder::create(cfg).ok());
}

int ffprobe_frame_count(const std::string& path) {
  const std::string cmd =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames "
      "-of csv=p=0 '" +
      path + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[256] = {0};
  const size_t n = std::fread(buf, 1, sizeof buf - 1, p);
  pclose(p);
  buf[n] = 0;
  return std::atoi(buf);
}

TEST(VideoFileWriter, ContainersReadBackWithEveryFrame) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ibrac_video_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  struct Case {
    Codec codec;
    const char* ext;
  };
  for (const Case& c :
       {Case{Codec::kAv1, "ivf"}, Case{Codec::kAv1, "webm"}, Case{Codec::kAv1, "mp4"},
        Case{Codec::kVp9, "ivf"}, Case{Codec::kVp9, "webm"}, Case{Codec::kVp9, "mp4"},
        Case{Codec::kH264, "mp4"}}) {
    const std::string path = (dir / (std::string(codec_name(c.codec)) + "." + c.ext)).string();
    auto enc = make_encoder(c.codec);
    ASSERT_TRUE(enc);
    auto w = VideoFileWriter::open(path, c.codec, kW, kH, 30);
    ASSERT_TRUE(w.ok()) << w.status().message();
    for (int t = 0; t < 7; ++t) {
      auto pkt = enc->encode(test_picture(kW, kH, t), t == 5);
      ASSERT_TRUE(pkt.ok());
      const Status s = (*w)->write(*pkt, t);
      ASSERT_TRUE(s.ok()) << path << ": " << s.message();
    }
    ASSERT_TRUE((*w)->finish().ok()) << path;
    EXPECT_EQ(ffprobe_frame_count(path), 7) << path;
  }
  EXPECT_FALSE(VideoFileWriter::open((dir / "x.ivf").string(), Codec::kH264, kW, kH, 30).ok());
  EXPECT_FALSE(VideoFileWriter::open((dir / "x.mkv").string(), Codec::kAv1, kW, kH, 30).ok());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ibrac::video
