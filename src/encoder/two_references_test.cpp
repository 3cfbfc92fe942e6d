// Two references per P-frame and hidden references coded ahead (bitstream version 2, sections
// 3.2, 3.4, 6.7; references_ahead.h, two_reference_order): the planner's order, a round trip in
// which the decoder shows exactly the encoder's frames and none of the hidden ones, a lost
// hidden reference named in the error, and the records a decoder must refuse.
#include <gtest/gtest.h>

#include <string>

#include "decoder/crc32.h"
#include "decoder/decoder.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/references_ahead.h"
#include "encoder/two_reference_stream_test_util.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

constexpr int kW = 64, kH = 48;

std::vector<Camera> orbit(const ModelRenderer& r, int frames, double step) {
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = step;
  return *make_camera_path(spec, r.bounds(), kW, kH);
}

std::string order_text(const std::vector<CodingStep>& steps) {
  std::string s;
  for (const CodingStep& st : steps) {
    if (st.kind == CodingStep::Kind::kPredicted) {
      s += "P" + std::to_string(st.frame) + "(";
      for (uint8_t slot : st.slots) s += std::to_string(slot);
      s += ") ";
    } else {
      s += (st.kind == CodingStep::Kind::kHiddenReference ? "H" : "I") + std::to_string(st.frame) +
           ">" + std::to_string(st.slot) + " ";
    }
  }
  return s;
}

TEST(TwoReferences, PlacesReferencesAroundWindowsAndOrdersTheStream) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 8, 2.0);
  const Vec3 c = stream_bounds(renderer->bounds()).center();
  // 2 degrees a frame, references at most 2 x 3.1 apart: every third frame, and the last.
  const std::vector<size_t> refs = place_references_around(cams, c, 3.1);
  ASSERT_EQ(refs, (std::vector<size_t>{0, 3, 6, 7}));
  // Frame 1 is nearer reference 0 (slot 0), frame 2 nearer reference 3 (slot 1).
  EXPECT_EQ(order_text(two_reference_order(cams, c, refs)),
            "I0>0 H3>1 P1(01) P2(10) P3(1) H6>0 P4(10) P5(01) P6(0) H7>1 P7(1) ");
  EXPECT_EQ(place_references_around(cams, c, 0.0), (std::vector<size_t>{0, 7}));  // off
  EXPECT_EQ(place_references_around({cams[0]}, c, 3.0), (std::vector<size_t>{0}));
}

using Stream = testing::TwoReferenceStream;

Stream encode_two_references(int frames) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, frames, 3.0);
  EncoderConfig cfg;
  cfg.max_references = 2;
  auto enc = std::move(Encoder::create(renderer, kW, kH, cfg).value());
  return testing::code_two_reference_stream(*enc, cams, 4.6);
}

TEST(TwoReferences, DecoderShowsTheEncodersFramesAndHidesTheReferencesAhead) {
  const Stream s = encode_two_references(7);  // references 0, 3, 6
  Decoder dec;
  ASSERT_TRUE(dec.set_sequence_header(s.file).ok());
  EXPECT_EQ(dec.header().version, 2);
  EXPECT_EQ(dec.header().max_references, 2);
  std::vector<uint32_t> shown;
  size_t two_reference_frames = 0;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    const std::span<const uint8_t> rec(s.file.data() + s.offsets[k], s.frames[k].record.size());
    DecodedFrame f;
    const Status st = dec.decode_frame(rec, s.offsets[k], &f);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(f.hidden, s.frames[k].stats.hidden) << k;
    EXPECT_EQ(f.color.pixels, s.frames[k].derived.pixels) << "record " << k;
    FrameHeader fh;
    ASSERT_TRUE(parse_frame_record(rec, s.offsets[k], dec.header(), &fh).ok());
    if (fh.references.size() == 2) ++two_reference_frames;
    if (!f.hidden) shown.push_back(f.frame_number);
  }
  EXPECT_EQ(shown, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6}));  // display order
  EXPECT_EQ(two_reference_frames, 4u);                             // 1, 2, 4, 5
  // A hidden reference's own frame (P from it alone, 6.0) is the reference, exactly.
  EXPECT_TRUE(s.frames[1].stats.hidden);
  EXPECT_EQ(s.frames[4].stats.frame, 3u);
  EXPECT_EQ(s.frames[4].derived.pixels, s.frames[1].derived.pixels);
}

TEST(TwoReferences, LostHiddenReferenceIsNamed) {
  const Stream s = encode_two_references(4);  // I0 H3 P1 P2 P3
  Decoder dec;
  ASSERT_TRUE(dec.set_sequence_header(s.file).ok());
  for (size_t k : {size_t{0}, size_t{2}, size_t{3}, size_t{4}}) {  // record 1, H3, lost
    const std::span<const uint8_t> rec(s.file.data() + s.offsets[k], s.frames[k].record.size());
    DecodedFrame f;
    const Status st = dec.decode_frame(rec, s.offsets[k], &f);
    if (k == 0) {
      ASSERT_TRUE(st.ok());
      continue;
    }
    EXPECT_EQ(st.code(), StatusCode::kCorrupt) << k;
    EXPECT_NE(st.message().find("references frame 3 in slot 1, which is empty"), std::string::npos)
        << st.message();
  }
}

// Re-seals a record after an edit of its fixed fields.
void reseal(std::vector<uint8_t>* rec) {
  const uint32_t crc = crc32(rec->data() + 4, rec->size() - 8);
  for (int i = 0; i < 4; ++i) (*rec)[rec->size() - 4 + i] = static_cast<uint8_t>(crc >> (8 * i));
}

TEST(TwoReferences, RecordsADecoderRefuses) {
  const Stream s = encode_two_references(4);
  SequenceHeader seq;
  ASSERT_TRUE(parse_sequence_header(s.file, &seq).ok());
  const std::vector<uint8_t>& p1 = s.frames[2].record;  // P1 from slots 0 and 1
  FrameHeader fh;
  ASSERT_TRUE(parse_frame_record(p1, 0, seq, &fh).ok());
  ASSERT_EQ(fh.references.size(), 2u);

  std::vector<uint8_t> twice = p1;  // both names on slot 0
  twice[120 + 5] = twice[120];
  reseal(&twice);
  Status st = parse_frame_record(twice, 0, seq, &fh);
  EXPECT_EQ(st.code(), StatusCode::kCorrupt);
  EXPECT_NE(st.message().find("slot 0 named twice"), std::string::npos) << st.message();

  std::vector<uint8_t> hidden_only = s.frames[1].record;  // H3 without store
  hidden_only[5] = 2;
  hidden_only[6] = kNoSlot;
  reseal(&hidden_only);
  st = parse_frame_record(hidden_only, 0, seq, &fh);
  EXPECT_EQ(st.code(), StatusCode::kCorrupt);
  EXPECT_NE(st.message().find("hidden frame that is not stored"), std::string::npos);

  // Version 1 knows neither several references nor the hidden bit.
  SequenceHeader v1 = seq;
  v1.version = 1;
  st = parse_frame_record(p1, 0, v1, &fh);
  EXPECT_EQ(st.code(), StatusCode::kUnsupported);
  EXPECT_NE(st.message().find("not in version 1"), std::string::npos);
  st = parse_frame_record(s.frames[1].record, 0, v1, &fh);
  EXPECT_EQ(st.code(), StatusCode::kCorrupt);
  EXPECT_NE(st.message().find("reserved flag bits"), std::string::npos);
}

TEST(TwoReferences, VersionOneHeadersStillParse) {
  SequenceHeader h;
  h.width = kW;
  h.height = kH;
  h.bounds = Aabb{{-1, -1, -1}, {1, 1, 1}};
  h.tolerance = 0.05;
  h.depth_bits = 12;
  h.version = 1;
  SequenceHeader got;
  ASSERT_TRUE(parse_sequence_header(write_sequence_header(h), &got).ok());
  EXPECT_EQ(got.version, 1);
  h.version = 3;
  const Status st = parse_sequence_header(write_sequence_header(h), &got);
  EXPECT_EQ(st.code(), StatusCode::kUnsupported);
  EXPECT_NE(st.message().find("this decoder reads version 1 to 2"), std::string::npos)
      << st.message();
}

}  // namespace
}  // namespace ibrac
