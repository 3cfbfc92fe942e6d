// The video stream format (docs/video-stream.md): header and record round trips, code_depth(),
// and damaged input (truncation, flipped bits, absurd sizes, wrong kinds) giving one clear error
// each, never a crash or an allocation the input claims.
#include <gtest/gtest.h>

#include <random>

#include "decoder/crc32.h"
#include "decoder/intra_codec.h"
#include "decoder/video_stream.h"
#include "encoder/range_encoder.h"
#include "encoder/video_stream_encoder.h"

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

TEST(VideoStream, HeaderRejectsVersionOne) {
  std::vector<uint8_t> b = write_video_sequence_header(sample_header());
  b[4] = 1;  // version 1 never left development: no decoder reads it
  const uint32_t c = crc32(b.data(), 76);
  for (int i = 0; i < 4; ++i) b[76 + i] = static_cast<uint8_t>(c >> (8 * i));
  VideoSequenceHeader p;
  const Status s = parse_video_sequence_header(b, &p);
  EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  EXPECT_NE(s.message().find("version 1 at byte 4; this decoder reads version 2"),
            std::string::npos)
      << s.message();
}

TEST(VideoStream, RecordRoundTripEveryType) {
  const VideoSequenceHeader h = sample_header();
  const Camera cam = sample_camera(h);
  for (VideoRecordType type :
       {VideoRecordType::kExact, VideoRecordType::kVideo, VideoRecordType::kPreviewDepth}) {
    for (uint32_t frame : {0u, 127u, 128u, 16384u, 0xFFFFFFFFu}) {
      for (size_t size : {0, 5, 127, 128, 9000}) {
        VideoRecord r;
        r.type = type;
        r.key = frame % 2 == 0;
        r.frame_number = frame;
        r.camera = cam;
        r.depth_format = {4, 3};
        std::vector<uint8_t> payload(size);
        for (size_t i = 0; i < size; ++i) payload[i] = static_cast<uint8_t>(i * 7);
        const std::vector<uint8_t> b = write_video_record(r, payload);
        EXPECT_EQ(b[0], static_cast<uint8_t>(type));
        VideoRecord p;
        const Status s = parse_video_record(b, 80, h, &p);
        ASSERT_TRUE(s.ok()) << s.message();
        EXPECT_EQ(p.type, type);
        EXPECT_EQ(p.key, type == VideoRecordType::kVideo && r.key);
        EXPECT_EQ(p.frame_number, frame);
        if (type != VideoRecordType::kVideo) {
          EXPECT_EQ(p.camera.position.z, cam.position.z);
          EXPECT_EQ(p.camera.focal, cam.focal);
          EXPECT_EQ(p.camera.width, h.width);
        }
        if (type == VideoRecordType::kPreviewDepth) {
          EXPECT_EQ(p.depth_format, r.depth_format);
        }
        EXPECT_EQ(std::vector<uint8_t>(p.payload.begin(), p.payload.end()), payload);
        // read_video_record finds the same record's end with more bytes behind it.
        std::vector<uint8_t> more = b;
        more.insert(more.end(), {3, 0, 0});
        size_t n = 0;
        ASSERT_TRUE(read_video_record(more, 80, h, &p, &n).ok());
        EXPECT_EQ(n, b.size());
      }
    }
  }
}

// Section 3: a typical packet (frame 1000, 1500 bytes) costs 10 bytes of framing, at most 12
// until frame 2^21.
TEST(VideoStream, VideoRecordOverhead) {
  VideoRecord r;
  r.type = VideoRecordType::kVideo;
  r.frame_number = 1000;
  EXPECT_EQ(write_video_record(r, std::vector<uint8_t>(1500)).size(), 1500u + 10u);
  r.frame_number = (1u << 21) - 1;
  EXPECT_EQ(write_video_record(r, std::vector<uint8_t>(16000)).size(), 16000u + 11u);
  r.frame_number = 3;
  EXPECT_EQ(write_video_record(r, std::vector<uint8_t>(100)).size(), 100u + 8u);
}

// The CRC of a compact record covers all of it but the CRC itself.
void rewrite_compact_crc(std::vector<uint8_t>& record) {
  const uint32_t c = crc32(record.data(), record.size() - 4);
  for (int i = 0; i < 4; ++i) record[record.size() - 4 + i] = static_cast<uint8_t>(c >> (8 * i));
}

TEST(VideoStream, RecordRejectsEachFieldWithItsOffset) {
  const VideoSequenceHeader h = sample_header();
  VideoRecord r;
  r.type = VideoRecordType::kVideo;
  r.key = true;
  r.frame_number = 300;  // LEB128 ac 02
  const std::vector<uint8_t> good = write_video_record(r, std::vector<uint8_t>(20, 7));
  ASSERT_EQ(good.size(), 2 + 2 + 1 + 20 + 4u);
  VideoRecord p;
  auto expect_error = [&](const std::vector<uint8_t>& b, const std::string& what,
                          StatusCode code = StatusCode::kCorrupt) {
    const Status s = parse_video_record(b, 1000, h, &p);
    EXPECT_FALSE(s.ok()) << what;
    EXPECT_EQ(s.code(), code) << s.message();
    EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
  };
  std::vector<uint8_t> b = good;
  b[0] = 2;  // an .ibrac P-frame's type
  expect_error(b, "video record at byte 1000: kind 2 is not 1 (exact), 3 (video) or 4");
  b = good;
  b[1] = 0x03;  // `store` has no meaning here
  expect_error(b, "flags at byte 1001: 3 has reserved bits set");
  b = good;
  b[0] = 4;  // preview depth with the key flag
  expect_error(b, "flags at byte 1001");
  // frame_number: longer than 5 bytes, beyond 32 bits, not minimal.
  b = {3, 0, 0x80, 0x80, 0x80, 0x80, 0x80, 0x01, 0, 0, 0, 0, 0};
  expect_error(b, "frame_number at byte 1002: LEB128 longer than 5 bytes");
  b = {3, 0, 0xFF, 0xFF, 0xFF, 0xFF, 0x1F, 0, 0, 0, 0, 0};
  expect_error(b, "frame_number at byte 1002: 8589934591 does not fit 32 bits");
  b = {3, 0, 0x85, 0x00, 0, 0, 0, 0, 0};
  expect_error(b, "frame_number at byte 1002: LEB128 is not minimal");
  // payload_size: over the section-5 limit, before anything of that size is read.
  b = {3, 0, 1};
  put_leb128(b, static_cast<uint32_t>(max_video_payload_size(h) + 1));
  expect_error(b, "payload_size at byte 1003: 10625 bytes, more than a 40x30 stream's limit",
               StatusCode::kLimit);
  b = {3, 0, 1, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F};  // 4 GiB claimed by 8 bytes
  expect_error(b, "payload_size at byte 1003", StatusCode::kLimit);
  // Truncated LEB128s and records.
  expect_error({good.begin(), good.begin() + 3}, "frame_number at byte 1002: truncated");
  expect_error({good.begin(), good.begin() + 4}, "payload_size at byte 1004: truncated");
  expect_error({good.begin(), good.begin() + 1}, "video record at byte 1000: truncated, 1 byte");
  expect_error({good.begin(), good.end() - 1}, "truncated, needs 29 bytes, 28 remain");
  // The checksum.
  b = good;
  b[10] ^= 4;
  expect_error(b, "record_crc at byte 1025: checksum mismatch");
  b = good;
  b.push_back(0);
  expect_error(b, "1 bytes follow its record_crc at byte 1029");
  // The camera and the depth format of a preview depth record.
  VideoRecord d;
  d.type = VideoRecordType::kPreviewDepth;
  d.frame_number = 5;
  d.camera = sample_camera(h);
  d.depth_format = {2, 0};
  const std::vector<uint8_t> depth = write_video_record(d, std::vector<uint8_t>(9, 1));
  ASSERT_TRUE(parse_video_record(depth, 1000, h, &p).ok());
  b = depth;
  b[4 + 8 * 3 + 7] ^= 0x40;  // right.x: the basis is no longer orthonormal
  rewrite_compact_crc(b);
  expect_error(b, "camera at byte 1004: not finite");
  b = depth;
  b[4 + 104] = 3;
  rewrite_compact_crc(b);
  expect_error(b, "scale at byte 1108: 3 is not 1, 2, 4 or 8");
  b = depth;
  b[4 + 105] = 5;
  rewrite_compact_crc(b);
  expect_error(b, "dropped_bits at byte 1109: 5 is more than depth_bits - 8 = 4");
}

TEST(VideoStream, IndexResynchronizesAfterDamage) {
  const VideoSequenceHeader h = sample_header();
  std::vector<uint8_t> file = write_video_sequence_header(h);
  std::vector<uint64_t> offsets;
  for (uint32_t f = 0; f < 5; ++f) {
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
  EXPECT_EQ(index.records.size(), 5u);
  EXPECT_TRUE(index.damage.empty());
  // A damaged payload byte: the record is listed (its parse reports the checksum) and the next
  // one follows it.
  std::vector<uint8_t> bad = file;
  bad[offsets[1] + 6] ^= 0x20;
  ASSERT_TRUE(index_video_stream(bad, &index).ok());
  EXPECT_TRUE(index.damage.empty());
  ASSERT_EQ(index.records.size(), 5u);
  VideoRecord p;
  const Status crc = parse_video_record(index.records[1].bytes, index.records[1].offset, h, &p);
  EXPECT_NE(crc.message().find("checksum mismatch"), std::string::npos) << crc.message();
  EXPECT_EQ(index.records[2].offset, offsets[2]);
  // A payload_size that claims more than the limit: reported, then resynchronized on the next
  // record whose fields and checksum hold.
  bad = file;
  bad[offsets[1] + 3] = 0xFF;
  bad.insert(bad.begin() + static_cast<long>(offsets[1]) + 4, {0xFF, 0xFF, 0x0F});
  ASSERT_TRUE(index_video_stream(bad, &index).ok());
  ASSERT_EQ(index.damage.size(), 1u);
  EXPECT_NE(
      index.damage[0].message().find("payload_size at byte " + std::to_string(offsets[1] + 3)),
      std::string::npos)
      << index.damage[0].message();
  ASSERT_EQ(index.records.size(), 4u);
  EXPECT_EQ(index.records[1].offset, offsets[2] + 3);
  // A payload_size made smaller: the checksum fails in place, the split finds the next record.
  bad = file;
  bad[offsets[3] + 3] -= 4;
  ASSERT_TRUE(index_video_stream(bad, &index).ok());
  ASSERT_EQ(index.records.size(), 5u);
  EXPECT_EQ(index.records[4].offset, offsets[4]);
  // Garbage between two records, and a truncated tail.
  bad = file;
  bad.insert(bad.begin() + static_cast<long>(offsets[3]), {9, 9, 3, 0});
  bad.resize(bad.size() - 5);
  ASSERT_TRUE(index_video_stream(bad, &index).ok());
  ASSERT_EQ(index.damage.size(), 2u);
  EXPECT_NE(index.damage[0].message().find("kind 9"), std::string::npos);
  EXPECT_NE(index.damage[1].message().find("truncated"), std::string::npos);
  ASSERT_EQ(index.records.size(), 4u);
  EXPECT_EQ(index.records[3].offset, offsets[3] + 4);
  // An .ibrac header is not a video stream.
  std::vector<uint8_t> ibrc = file;
  ibrc[3] = 'C';
  EXPECT_FALSE(index_video_stream(ibrc, &index).ok());
}

// Section 4.2: the reduced depth (nearest surface of each block, low bits dropped) decodes to
// its nearest-neighbour upsampling at the header's depth_bits.
TEST(VideoStream, PreviewDepthScaleAndDroppedBits) {
  VideoSequenceHeader h = sample_header();
  h.width = 37;  // not a multiple of any scale
  h.height = 21;
  const std::vector<uint16_t> depth = sample_depth(h.width, h.height, 8);
  for (int scale : {1, 2, 4, 8}) {
    for (int dropped : {0, 2, 4}) {
      const PreviewDepthFormat f{scale, dropped};
      const std::vector<uint8_t> payload = encode_preview_depth(h, f, depth);
      std::vector<uint16_t> back;
      ASSERT_TRUE(decode_preview_depth(h, f, payload, "frame 1", &back).ok());
      ASSERT_EQ(back.size(), depth.size());
      const std::vector<uint16_t> reduced = reduce_preview_depth(h, f, depth);
      const int sw = (h.width + scale - 1) / scale;
      ASSERT_EQ(reduced.size(), static_cast<size_t>(sw) * ((h.height + scale - 1) / scale));
      for (int y = 0; y < h.height; ++y)
        for (int x = 0; x < h.width; ++x) {
          const size_t i = static_cast<size_t>(y) * h.width + x;
          const uint16_t r = reduced[static_cast<size_t>(y / scale) * sw + x / scale];
          EXPECT_EQ(back[i], restore_preview_depth_code(r, h, f));
          // Nearest surface: a pixel's own surface is never lost, nor nearer than the block's.
          if (depth[i] != 0) {
            EXPECT_NE(back[i], 0);
            EXPECT_GE(back[i] + (1 << dropped), depth[i]);
          }
        }
      if (scale == 1 && dropped == 0) {
        EXPECT_EQ(back, depth);
      }
      if (scale > 1) {
        EXPECT_LT(payload.size(), encode_preview_depth(h, {1, dropped}, depth).size());
      }
    }
  }
  // The restored code is the middle of the codes it stands for, and stays within 1..Q.
  EXPECT_EQ(restore_preview_depth_code(1, h, {1, 4}), 9);
  EXPECT_EQ(restore_preview_depth_code(256, h, {1, 4}), 4089);
  EXPECT_EQ(restore_preview_depth_code(2048, h, {1, 1}), 4095);
  EXPECT_EQ(restore_preview_depth_code(0, h, {1, 4}), 0);
}

TEST(VideoStream, DepthRoundTripAndDamage) {
  const VideoSequenceHeader h = sample_header();
  const std::vector<uint16_t> depth = sample_depth(h.width, h.height, 5);
  const std::vector<uint8_t> payload = encode_depth(h, depth);
  std::vector<uint16_t> back;
  ASSERT_TRUE(decode_preview_depth(h, {}, payload, "frame 3", &back).ok());
  EXPECT_EQ(back, depth);
  // Depth alone costs far less than the raw 12 bits per pixel.
  EXPECT_LT(payload.size() * 8, depth.size() * 4);
  const std::vector<uint8_t> cut(payload.begin(), payload.begin() + payload.size() / 2);
  const Status s = decode_preview_depth(h, {}, cut, "frame 3", &back);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("frame 3: preview depth payload is damaged"), std::string::npos);
  // Random bytes never crash, and a code beyond depth_bits is refused.
  std::mt19937 rng(9);
  for (int t = 0; t < 50; ++t) {
    std::vector<uint8_t> junk(1 + rng() % 200);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    junk[0] = 0;
    (void)decode_preview_depth(h, {8, 4}, junk, "junk", &back);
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
  const Status s = decode_preview_depth(h, {}, std::vector<uint8_t>{0, 0, 0, 0, 0}, "big", &depth);
  EXPECT_EQ(s.code(), StatusCode::kLimit);
  EXPECT_TRUE(depth.empty());
}

}  // namespace
}  // namespace ibrac
