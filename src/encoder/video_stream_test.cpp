// The video stream format (docs/video-stream.md): header and record round trips, code_depth(),
// and damaged input (truncation, flipped bits, absurd sizes, wrong kinds) giving one clear error
// each, never a crash or an allocation the input claims.
#include <gtest/gtest.h>

#include <random>

#include "decoder/crc32.h"
#include "decoder/intra_codec.h"
#include "decoder/video_stream.h"
#include "encoder/range_encoder.h"

namespace ibrac {
namespace {

VideoSequenceHeader sample_header() {
  VideoSequenceHeader h;
  h.width = 40;
  h.height = 30;
  h.bounds = Aabb{{-1, -2, -3}, {4, 5, 6}};
  h.background = {10, 20, 30};
  h.depth_bits = 12;
  h.codec = VideoCodecId::kVp9;
  return h;
}

Camera sample_camera(const VideoSequenceHeader& h) {
  return look_at({0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 35.0, h.width, h.height);
}

// A depth image with background, smooth slopes and jumps: what a render gives.
std::vector<uint16_t> sample_depth(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint16_t> d(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool bg = (x - w / 2) * (x - w / 2) + (y - h / 2) * (y - h / 2) > (w * w) / 6;
      d[static_cast<size_t>(y) * w + x] =
          bg ? 0 : static_cast<uint16_t>(1000 + 7 * x + 3 * y + (x > w / 2 ? 500 : 0) + rng() % 3);
    }
  return d;
}

std::vector<uint8_t> encode_depth(const VideoSequenceHeader& h, std::vector<uint16_t> depth) {
  RangeEncoder rc;
  (void)code_depth(rc, h.width, h.height, (1u << h.depth_bits) - 1u, depth.data());
  return rc.finish();
}

void rewrite_crc(std::vector<uint8_t>& record) {
  const uint32_t c = crc32(record.data() + 4, record.size() - 8);
  for (int i = 0; i < 4; ++i) record[record.size() - 4 + i] = static_cast<uint8_t>(c >> (8 * i));
}

TEST(VideoStream, HeaderRoundTrip) {
  const VideoSequenceHeader h = sample_header();
  const std::vector<uint8_t> b = write_video_sequence_header(h);
  ASSERT_EQ(b.size(), 80u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "IBRV");
  EXPECT_TRUE(is_video_stream(b));
  VideoSequenceHeader p;
  ASSERT_TRUE(parse_video_sequence_header(b, &p).ok());
  EXPECT_EQ(p.width, 40);
  EXPECT_EQ(p.height, 30);
  EXPECT_EQ(p.bounds.lo.y, -2);
  EXPECT_EQ(p.bounds.hi.z, 6);
  EXPECT_EQ(p.background, h.background);
  EXPECT_EQ(p.depth_bits, 12);
  EXPECT_EQ(p.codec, VideoCodecId::kVp9);
  EXPECT_EQ(p.color, kColorBt709Limited);
  EXPECT_EQ(b[64], 2);
  EXPECT_EQ(b[65], 1);
}

TEST(VideoStream, HeaderRejectsDamage) {
  const std::vector<uint8_t> good = write_video_sequence_header(sample_header());
  VideoSequenceHeader p;
  auto expect_error = [&](std::vector<uint8_t> b, const std::string& what) {
    const Status s = parse_video_sequence_header(b, &p);
    EXPECT_FALSE(s.ok()) << what;
    EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
  };
  expect_error({good.begin(), good.begin() + 50}, "truncated");
  expect_error({good.begin(), good.begin() + 3}, "too short");
  std::vector<uint8_t> b = good;
  b[20] ^= 1;
  expect_error(b, "checksum mismatch at byte 76");
  b = good;
  b[3] = 'C';  // an .ibrac stream is not a video stream
  expect_error(b, "not an ibrac video stream");
  auto with_crc = [](std::vector<uint8_t> b) {
    const uint32_t c = crc32(b.data(), 76);
    for (int i = 0; i < 4; ++i) b[76 + i] = static_cast<uint8_t>(c >> (8 * i));
    return b;
  };
  b = good;
  b[64] = 9;
  expect_error(with_crc(b), "codec 9 at byte 64");
  b = good;
  b[65] = 2;
  expect_error(with_crc(b), "color 2 at byte 65");
  b = good;
  b[70] = 1;
  expect_error(with_crc(b), "reserved bytes");
  b = good;
  b[8] = 0xFF;
  b[9] = 0xFF;  // width 65535
  expect_error(with_crc(b), "outside 1..8192");
}

TEST(VideoStream, RecordRoundTripEveryType) {
  const VideoSequenceHeader h = sample_header();
  const Camera cam = sample_camera(h);
  for (VideoRecordType type :
       {VideoRecordType::kExact, VideoRecordType::kVideo, VideoRecordType::kPreviewDepth}) {
    for (bool key : {false, true}) {
      VideoRecord r;
      r.type = type;
      r.key = key;
      r.frame_number = 77;
      r.camera = cam;
      const std::vector<uint8_t> payload = {1, 2, 3, 4, 5};
      const std::vector<uint8_t> b = write_video_record(r, payload);
      EXPECT_EQ(b.size(), 4 + 116 + 5 + 4u);
      EXPECT_EQ(b[4], static_cast<uint8_t>(type));
      EXPECT_EQ(b[6], kNoSlot);
      EXPECT_EQ(b[7], 0);
      VideoRecord p;
      const Status s = parse_video_record(b, 80, h, &p);
      ASSERT_TRUE(s.ok()) << s.message();
      EXPECT_EQ(p.type, type);
      EXPECT_EQ(p.key, type == VideoRecordType::kVideo && key);
      EXPECT_EQ(p.frame_number, 77u);
      EXPECT_EQ(p.camera.position.z, cam.position.z);
      EXPECT_EQ(p.camera.focal, cam.focal);
      EXPECT_EQ(p.camera.width, h.width);
      EXPECT_EQ(std::vector<uint8_t>(p.payload.begin(), p.payload.end()), payload);
    }
  }
}

TEST(VideoStream, RecordRejectsDamage) {
  const VideoSequenceHeader h = sample_header();
  VideoRecord r;
  r.type = VideoRecordType::kVideo;
  r.key = true;
  r.camera = sample_camera(h);
  const std::vector<uint8_t> good = write_video_record(r, std::vector<uint8_t>(20, 7));
  VideoRecord p;
  auto expect_error = [&](const std::vector<uint8_t>& b, const std::string& what) {
    const Status s = parse_video_record(b, 1000, h, &p);
    EXPECT_FALSE(s.ok()) << what;
    EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
  };
  expect_error({good.begin(), good.end() - 3}, "size field says");
  expect_error({good.begin(), good.begin() + 2}, "truncated size field");
  std::vector<uint8_t> b = good;
  b[50] ^= 4;
  expect_error(b, "checksum mismatch");
  b = good;
  b[4] = 2;  // an .ibrac P-frame type
  rewrite_crc(b);
  expect_error(b, "at byte 1004: unknown video stream record type 2");
  b = good;
  b[5] = 1;  // `store` has no meaning here
  rewrite_crc(b);
  expect_error(b, "reserved flag bits");
  b = good;
  b[4] = 4;  // preview depth with the key flag
  rewrite_crc(b);
  expect_error(b, "reserved flag bits");
  b = good;
  b[6] = 0;
  rewrite_crc(b);
  expect_error(b, "store slot");
  b = good;
  b[7] = 1;
  rewrite_crc(b);
  expect_error(b, "references");
  b = good;
  b[116] ^= 0x10;  // payload size no longer matches
  rewrite_crc(b);
  expect_error(b, "payload size");
  // An absurd record is refused before anything is read from it.
  std::vector<uint8_t> huge(max_video_record_size(h) + 1, 0);
  expect_error(huge, "limit");
}

TEST(VideoStream, IndexResynchronizesAfterDamage) {
  const VideoSequenceHeader h = sample_header();
  std::vector<uint8_t> file = write_video_sequence_header(h);
  std::vector<uint64_t> offsets;
  for (uint32_t f = 0; f < 4; ++f) {
    VideoRecord r;
    r.type = f == 2 ? VideoRecordType::kPreviewDepth : VideoRecordType::kVideo;
    r.key = f == 0;
    r.frame_number = f;
    r.camera = sample_camera(h);
    const auto rec = write_video_record(r, std::vector<uint8_t>(10 + f, static_cast<uint8_t>(f)));
    offsets.push_back(file.size());
    file.insert(file.end(), rec.begin(), rec.end());
  }
  VideoStreamIndex index;
  ASSERT_TRUE(index_video_stream(file, &index).ok());
  EXPECT_EQ(index.records.size(), 4u);
  EXPECT_TRUE(index.damage.empty());
  // A size field claiming 4 GiB: reported, and the split resumes at the next good record.
  std::vector<uint8_t> bad = file;
  bad[offsets[1] + 3] = 0xFF;
  ASSERT_TRUE(index_video_stream(bad, &index).ok());
  ASSERT_EQ(index.damage.size(), 1u);
  EXPECT_NE(index.damage[0].message().find("impossible"), std::string::npos);
  ASSERT_EQ(index.records.size(), 3u);
  EXPECT_EQ(index.records[1].offset, offsets[2]);
  // Truncated tail.
  std::vector<uint8_t> cut(file.begin(), file.end() - 5);
  ASSERT_TRUE(index_video_stream(cut, &index).ok());
  EXPECT_EQ(index.records.size(), 3u);
  ASSERT_EQ(index.damage.size(), 1u);
  EXPECT_NE(index.damage[0].message().find("truncated"), std::string::npos);
  // An .ibrac header is not a video stream.
  std::vector<uint8_t> ibrc = file;
  ibrc[3] = 'C';
  EXPECT_FALSE(index_video_stream(ibrc, &index).ok());
}

TEST(VideoStream, DepthRoundTripAndDamage) {
  const VideoSequenceHeader h = sample_header();
  const std::vector<uint16_t> depth = sample_depth(h.width, h.height, 5);
  const std::vector<uint8_t> payload = encode_depth(h, depth);
  std::vector<uint16_t> back;
  ASSERT_TRUE(decode_preview_depth(h, payload, "frame 3", &back).ok());
  EXPECT_EQ(back, depth);
  // Depth alone costs far less than the raw 12 bits per pixel.
  EXPECT_LT(payload.size() * 8, depth.size() * 4);
  const std::vector<uint8_t> cut(payload.begin(), payload.begin() + payload.size() / 2);
  const Status s = decode_preview_depth(h, cut, "frame 3", &back);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("frame 3: preview depth payload is damaged"), std::string::npos);
  // Random bytes never crash, and a code beyond depth_bits is refused.
  std::mt19937 rng(9);
  for (int t = 0; t < 50; ++t) {
    std::vector<uint8_t> junk(1 + rng() % 200);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    junk[0] = 0;
    (void)decode_preview_depth(h, junk, "junk", &back);
  }
}

// code_depth() is code_intra()'s depth half: the same contexts give the same bits for depth, so
// the one coder serves both and an I-frame's depth costs what a preview depth record costs.
TEST(VideoStream, CodeDepthMatchesIntraDepthModel) {
  const VideoSequenceHeader h = sample_header();
  const std::vector<uint16_t> depth = sample_depth(h.width, h.height, 6);
  ColorImage color(h.width, h.height, Rgb8{5, 6, 7});
  RangeEncoder rc;
  std::vector<uint16_t> d = depth;
  (void)code_intra(rc, h.width, h.height, (1u << h.depth_bits) - 1u, d.data(), color.pixels.data());
  const std::vector<uint8_t> intra = rc.finish();
  ColorImage back_color;
  std::vector<uint16_t> back_depth;
  ASSERT_TRUE(decode_exact_frame(h, intra, "exact", &back_color, &back_depth).ok());
  EXPECT_EQ(back_depth, depth);
  EXPECT_EQ(back_color.pixels, color.pixels);
  // A constant colour costs almost nothing beyond the depth.
  const std::vector<uint8_t> alone = encode_depth(h, depth);
  EXPECT_LE(alone.size(), intra.size());
  EXPECT_GT(alone.size() + 64, intra.size());
}

TEST(VideoStream, DecodersRefuseOutOfLimitSizes) {
  VideoSequenceHeader h = sample_header();
  h.width = 8192;
  h.height = 8192;
  std::vector<uint16_t> depth;
  const Status s = decode_preview_depth(h, std::vector<uint8_t>{0, 0, 0, 0, 0}, "big", &depth);
  EXPECT_EQ(s.code(), StatusCode::kLimit);
  EXPECT_TRUE(depth.empty());
}

}  // namespace
}  // namespace ibrac
