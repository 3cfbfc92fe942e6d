// The decoder on untrusted bytes (issue 3, "Bad input"): truncated streams, flipped bits, a
// wrong magic or version, absurd sizes, frames naming a missing reference. Each must give an
// error naming what and where, never a crash, a hang, or an allocation the stream claims; and
// decoding resumes at the next frame whose reference is intact.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "decoder/crc32.h"
#include "decoder/decoder.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

struct Recorded {
  std::vector<uint8_t> file;
  std::vector<uint64_t> offsets;  // of each frame record
  std::vector<ColorImage> frames;
  std::vector<FrameType> types;
};

Recorded record(bool derived, int frames = 9) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = 3;
  auto cams = make_camera_path(spec, renderer->bounds(), 64, 48);
  EncoderConfig cfg;
  cfg.iframe_interval = 4;
  cfg.max_residual = 0.5;
  cfg.max_angle = 0;
  cfg.derived_references = derived;
  auto enc = Encoder::create(renderer, 64, 48, cfg);
  Recorded r;
  r.file = (*enc)->sequence_header();
  for (const Camera& c : *cams) {
    auto f = (*enc)->encode(c);
    r.offsets.push_back(r.file.size());
    r.file.insert(r.file.end(), f->record.begin(), f->record.end());
    r.frames.push_back(f->derived);
    r.types.push_back(f->stats.type);
  }
  return r;
}

// Decodes a whole file the way `ibrac decode` does; returns the frames it could decode.
std::map<uint32_t, ColorImage> decode_all(const std::vector<uint8_t>& file,
                                          std::vector<std::string>* errors) {
  std::map<uint32_t, ColorImage> out;
  StreamIndex index;
  const Status s = index_stream(file, &index);
  if (!s.ok()) {
    errors->push_back(s.message());
    return out;
  }
  for (const Status& d : index.damage) errors->push_back(d.message());
  Decoder dec;
  if (!dec.set_sequence_header(file).ok()) return out;
  for (const RecordSpan& r : index.frames) {
    DecodedFrame f;
    const Status st = dec.decode_frame(r.bytes, r.offset, &f);
    if (st.ok())
      out[f.frame_number] = f.color;
    else
      errors->push_back(st.message());
  }
  return out;
}

TEST(DamagedStream, IntactStreamDecodesCompletely) {
  const Recorded r = record(false);
  std::vector<std::string> errors;
  auto frames = decode_all(r.file, &errors);
  EXPECT_TRUE(errors.empty());
  ASSERT_EQ(frames.size(), r.frames.size());
  for (size_t i = 0; i < r.frames.size(); ++i) EXPECT_TRUE(frames[i].pixels == r.frames[i].pixels);
}

TEST(DamagedStream, WrongMagicVersionAndHeaderFieldsAreRejected) {
  const Recorded r = record(false, 2);
  SequenceHeader h;
  std::vector<uint8_t> bad = r.file;
  bad[0] = 'X';
  Status s = parse_sequence_header(bad, &h);
  EXPECT_NE(s.message().find("magic"), std::string::npos) << s.message();

  bad = r.file;
  bad[4] = 9;  // version 9
  s = parse_sequence_header(bad, &h);
  EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  EXPECT_NE(s.message().find("version 9"), std::string::npos) << s.message();

  auto with_crc = [](std::vector<uint8_t> b) {
    const uint32_t c = crc32(b.data(), 76);
    for (int i = 0; i < 4; ++i) b[76 + i] = static_cast<uint8_t>(c >> (8 * i));
    return b;
  };
  bad = r.file;
  bad[8] = 0, bad[9] = 0;  // width 0
  s = parse_sequence_header(with_crc(bad), &h);
  EXPECT_NE(s.message().find("image size"), std::string::npos) << s.message();
  bad = r.file;
  bad[8] = 0xFF, bad[9] = 0xFF;  // width 65535: a decoder would allocate 65535 x height
  s = parse_sequence_header(with_crc(bad), &h);
  EXPECT_EQ(s.code(), StatusCode::kLimit) << s.message();
  bad = r.file;
  bad[20] ^= 0x80;  // flip a bit inside the bounds without fixing the checksum
  s = parse_sequence_header(bad, &h);
  EXPECT_NE(s.message().find("checksum"), std::string::npos) << s.message();
  s = parse_sequence_header(std::span<const uint8_t>(r.file.data(), 30), &h);
  EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
}

TEST(DamagedStream, TruncationAnywhereKeepsEveryCompleteFrame) {
  const Recorded r = record(false);
  for (size_t cut = 81; cut < r.file.size(); cut += 97) {
    std::vector<uint8_t> part(r.file.begin(), r.file.begin() + static_cast<long>(cut));
    std::vector<std::string> errors;
    auto frames = decode_all(part, &errors);
    size_t complete = 0;
    while (complete < r.offsets.size() &&
           (complete + 1 < r.offsets.size() ? r.offsets[complete + 1] : r.file.size()) <= cut)
      ++complete;
    EXPECT_EQ(frames.size(), complete) << "cut at " << cut;
    const bool at_boundary = std::find(r.offsets.begin(), r.offsets.end(), cut) != r.offsets.end();
    if (!at_boundary) {
      ASSERT_FALSE(errors.empty()) << "cut at " << cut;
      EXPECT_NE(errors[0].find("at byte"), std::string::npos) << errors[0];
    }
  }
}

TEST(DamagedStream, DamagedPFrameIsReportedAndTheRestStillDecodes) {
  const Recorded r = record(false);
  ASSERT_EQ(r.types[2], FrameType::kPredicted);
  std::vector<uint8_t> bad = r.file;
  bad[r.offsets[2] + 200] ^= 0x10;  // inside frame 2's payload
  std::vector<std::string> errors;
  auto frames = decode_all(bad, &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("at byte " + std::to_string(r.offsets[2])), std::string::npos)
      << errors[0];
  EXPECT_NE(errors[0].find("checksum"), std::string::npos) << errors[0];
  // Frame 2 is lost; the others predict from the intact I-frame and decode exactly.
  EXPECT_EQ(frames.count(2), 0u);
  EXPECT_EQ(frames.size(), r.frames.size() - 1);
  for (auto& [n, img] : frames) EXPECT_TRUE(img.pixels == r.frames[n].pixels) << n;
}

TEST(DamagedStream, LostReferenceChainRecoversAtTheNextIFrame) {
  const Recorded r = record(true);  // every P-frame is the next one's reference
  ASSERT_EQ(r.types[4], FrameType::kIntra);
  std::vector<uint8_t> bad = r.file;
  bad[r.offsets[1] + 150] ^= 0x01;
  std::vector<std::string> errors;
  auto frames = decode_all(bad, &errors);
  // Frame 1 is damaged; 2 and 3 name it (through the chain) and are refused; 4 is an I-frame.
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors[1].find("frame 2"), std::string::npos) << errors[1];
  EXPECT_NE(errors[1].find("references frame 1"), std::string::npos) << errors[1];
  for (uint32_t n : {0u, 4u, 5u, 6u, 7u, 8u}) {
    ASSERT_EQ(frames.count(n), 1u) << n;
    EXPECT_TRUE(frames[n].pixels == r.frames[n].pixels) << n;
  }
}

TEST(DamagedStream, FrameWithoutItsIFrameNamesTheMissingReference) {
  const Recorded r = record(false, 3);
  std::vector<uint8_t> bad(r.file.begin(), r.file.begin() + 80);
  bad.insert(bad.end(), r.file.begin() + static_cast<long>(r.offsets[1]), r.file.end());
  std::vector<std::string> errors;
  auto frames = decode_all(bad, &errors);
  EXPECT_TRUE(frames.empty());
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("references frame 0 in slot 0, which is empty"), std::string::npos)
      << errors[0];
}

TEST(DamagedStream, ImpossibleSizeFieldIsSkippedByResynchronizing) {
  const Recorded r = record(false);
  std::vector<uint8_t> bad = r.file;
  for (int i = 0; i < 4; ++i) bad[r.offsets[3] + i] = 0xFF;  // frame 3 claims 4 GiB
  std::vector<std::string> errors;
  auto frames = decode_all(bad, &errors);
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(errors[0].find("at byte " + std::to_string(r.offsets[3])), std::string::npos)
      << errors[0];
  EXPECT_EQ(frames.count(3), 0u);
  EXPECT_EQ(frames.size(), r.frames.size() - 1);
}

// Random damage of every kind: the decoder returns, never crashes or hangs; frames it accepts
// are whole (a checksum protects each record).
TEST(DamagedStream, RandomMutationsNeverCrash) {
  const Recorded r = record(true, 6);
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bad = r.file;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const size_t pos = rng() % bad.size();
      switch (rng() % 4) {
        case 0:
          bad[pos] ^= static_cast<uint8_t>(1u << (rng() % 8));
          break;
        case 1:
          bad[pos] = static_cast<uint8_t>(rng());
          break;
        case 2:
          bad.resize(std::max<size_t>(1, pos));
          break;
        case 3:
          bad.insert(bad.begin() + static_cast<long>(pos), static_cast<uint8_t>(rng()));
          break;
      }
    }
    std::vector<std::string> errors;
    auto frames = decode_all(bad, &errors);
    for (auto& [n, img] : frames) {
      if (n < r.frames.size()) {
        EXPECT_EQ(img.pixels.size(), r.frames[n].pixels.size());
      }
    }
  }
}

}  // namespace
}  // namespace ibrac
