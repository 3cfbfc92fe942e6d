// Decoder::predict (issue 10): R_I run before a frame's record arrives never changes what is
// decoded. Streams with one and two references per P-frame, hidden references and derived
// references are decoded plainly and again with right, wrong and stale predictions before each
// record; every frame must be the same bits, and the kept walks must be used exactly when the
// record's camera and references match them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "decoder/decoder.h"
#include "decoder/reference_choice.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/references_ahead.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

constexpr int kW = 64, kH = 48;

struct Stream {
  std::vector<uint8_t> header;
  std::vector<std::vector<uint8_t>> records;
  std::vector<Camera> cameras;  // of each record
  double max_angle = 0;
};

std::vector<Camera> orbit(const ModelRenderer& r, int frames, double step) {
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = step;
  return *make_camera_path(spec, r.bounds(), kW, kH);
}

void add(Stream* s, StatusOr<EncodedFrame> f, const Camera& camera) {
  ASSERT_TRUE(f.ok()) << f.status().message();
  s->records.push_back(std::move(f->record));
  s->cameras.push_back(camera);
}

// An encoder of builtin:mesh with two reference slots, `s` given its header.
std::unique_ptr<Encoder> two_slot_encoder(const std::shared_ptr<const ModelRenderer>& renderer,
                                          Stream* s) {
  EncoderConfig cfg;
  cfg.max_references = 2;
  auto enc = std::move(Encoder::create(renderer, kW, kH, cfg).value());
  s->header = enc->sequence_header();
  return enc;
}

// Two references per P-frame and hidden references ahead (I0 H3 P1(01) P2(10) P3(1) H6 ...).
Stream two_reference_stream() {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 8, 3.0);
  Stream s;
  auto enc = two_slot_encoder(renderer, &s);
  const Vec3 c = enc->header().bounds.center();
  s.max_angle = 0;  // predict() walks both nearest, as the order names both
  for (const CodingStep& st : two_reference_order(cams, c, place_references_around(cams, c, 4.6))) {
    const uint32_t n = static_cast<uint32_t>(st.frame);
    add(&s,
        st.kind == CodingStep::Kind::kPredicted
            ? enc->encode_predicted_from(cams[st.frame], n, st.slots)
            : enc->encode_placed_reference(cams[st.frame], n, st.slot,
                                           st.kind == CodingStep::Kind::kHiddenReference),
        cams[st.frame]);
  }
  return s;
}

// One reference, each P-frame's derived image the next reference (depth codes derived too),
// and I-frames forced by the angle.
Stream derived_reference_stream() {
  auto renderer = testing::coarse_builtin("volume");
  const auto cams = orbit(*renderer, 10, 2.5);
  EncoderConfig cfg;
  cfg.derived_references = true;
  cfg.max_angle = 6;
  auto enc = std::move(Encoder::create(renderer, kW, kH, cfg).value());
  Stream s;
  s.header = enc->sequence_header();
  s.max_angle = cfg.max_angle;
  for (const Camera& cam : cams) add(&s, enc->encode(cam), cam);
  return s;
}

std::vector<DecodedFrame> decode_plainly(const Stream& s) {
  Decoder dec;
  EXPECT_TRUE(dec.set_sequence_header(s.header).ok());
  std::vector<DecodedFrame> frames(s.records.size());
  uint64_t offset = s.header.size();
  for (size_t k = 0; k < s.records.size(); ++k) {
    const Status st = dec.decode_frame(s.records[k], offset, &frames[k]);
    EXPECT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(frames[k].predicted_walks, 0);
    offset += s.records[k].size();
  }
  return frames;
}

// The camera moved by one ulp in x: a camera no record of the stream carries.
Camera nudged(Camera c) {
  c.position.x = std::nextafter(c.position.x, 1e300);
  return c;
}

enum class Guess {
  kRight,  // the record's own camera, just before it
  kWrong,  // one ulp off
  kStale,  // the record's camera, but before the record ahead of it (which may replace a slot)
  kAll,    // right, wrong and the next record's camera, all before it
};

struct Tally {
  int frames_predicted = 0;  // P-frames with every walk kept
  int walks_used = 0;
};

Tally decode_predicting(const Stream& s, Guess guess, const std::vector<DecodedFrame>& plain) {
  Decoder dec;
  EXPECT_TRUE(dec.set_sequence_header(s.header).ok());
  Tally t;
  uint64_t offset = s.header.size();
  for (size_t k = 0; k < s.records.size(); ++k) {
    const Camera& cam = s.cameras[k];
    switch (guess) {
      case Guess::kRight:
        EXPECT_TRUE(dec.predict(cam, s.max_angle).ok());
        break;
      case Guess::kWrong:
        EXPECT_TRUE(dec.predict(nudged(cam), s.max_angle).ok());
        break;
      case Guess::kStale:
        if (k + 1 < s.records.size()) {
          EXPECT_TRUE(dec.predict(s.cameras[k + 1], s.max_angle).ok());
        }
        break;
      case Guess::kAll:
        EXPECT_TRUE(dec.predict(nudged(cam), s.max_angle).ok());
        EXPECT_TRUE(dec.predict(cam, s.max_angle).ok());
        if (k + 1 < s.records.size()) {
          EXPECT_TRUE(dec.predict(s.cameras[k + 1], s.max_angle).ok());
        }
        break;
    }
    EXPECT_LE(dec.kept_walks(), Decoder::kMaxKeptWalks);
    DecodedFrame f;
    const Status st = dec.decode_frame(s.records[k], offset, &f);
    offset += s.records[k].size();
    EXPECT_TRUE(st.ok()) << st.message();
    const std::string where = "record " + std::to_string(k);
    EXPECT_EQ(f.frame_number, plain[k].frame_number) << where;
    EXPECT_EQ(f.stored_slot, plain[k].stored_slot) << where;
    EXPECT_EQ(f.residual_pixels, plain[k].residual_pixels) << where;
    EXPECT_EQ(f.color.pixels, plain[k].color.pixels) << where;
    // The references it stores are the same too: the frames after it compare them.
    if (f.type == FrameType::kIntra || guess == Guess::kWrong) {
      EXPECT_EQ(f.predicted_walks, 0) << where;
    }
    t.walks_used += f.predicted_walks;
    if (f.type == FrameType::kPredicted && f.predicted_walks > 0) ++t.frames_predicted;
  }
  return t;
}

int predicted_frames(const Stream& s) {
  int n = 0;
  for (const auto& r : s.records) n += r[4] == 2 ? 1 : 0;  // frame_type, section 3.1
  return n;
}

TEST(Prediction, TwoReferencesSameFramesWithRightWrongAndStalePredictions) {
  const Stream s = two_reference_stream();
  const std::vector<DecodedFrame> plain = decode_plainly(s);
  const int p_frames = predicted_frames(s);
  ASSERT_GE(p_frames, 5);
  // Right: every P-frame's walks were run ahead (the rule names the record's own slots here).
  const Tally right = decode_predicting(s, Guess::kRight, plain);
  EXPECT_EQ(right.frames_predicted, p_frames);
  EXPECT_GT(right.walks_used, p_frames);  // some frames name two references
  EXPECT_EQ(decode_predicting(s, Guess::kWrong, plain).walks_used, 0);
  // Stale: a walk run before a hidden reference replaced its slot must not be used; the frames
  // that follow a P-frame (whose slots did not change) still use theirs.
  const Tally stale = decode_predicting(s, Guess::kStale, plain);
  EXPECT_GT(stale.walks_used, 0);
  EXPECT_LT(stale.walks_used, right.walks_used);
  EXPECT_EQ(decode_predicting(s, Guess::kAll, plain).frames_predicted, p_frames);
}

TEST(Prediction, DerivedReferencesSameFramesWithRightWrongAndStalePredictions) {
  const Stream s = derived_reference_stream();
  const std::vector<DecodedFrame> plain = decode_plainly(s);
  const int p_frames = predicted_frames(s);
  ASSERT_GE(p_frames, 4);
  EXPECT_EQ(decode_predicting(s, Guess::kRight, plain).frames_predicted, p_frames);
  EXPECT_EQ(decode_predicting(s, Guess::kWrong, plain).walks_used, 0);
  // Every frame replaces the reference: a walk run a record early is always stale.
  EXPECT_EQ(decode_predicting(s, Guess::kStale, plain).walks_used, 0);
  EXPECT_EQ(decode_predicting(s, Guess::kAll, plain).frames_predicted, p_frames);
}

// The second walk ahead follows the server (Decoder::predict): after a P-frame that names one
// of the two references it could have named, predict() walks the nearest only, until a P-frame
// names two again or a reference is stored. The frames are the plain decode's throughout.
TEST(Prediction, WalksTheSecondAheadOnlyWhileTheServerNamesIt) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  const auto cams = orbit(*renderer, 9, 2.0);
  Stream s;
  auto enc = two_slot_encoder(renderer, &s);
  const Vec3 center = enc->header().bounds.center();
  // Slot 0 at the first camera, slot 1 at the last; P-frames in between name the nearest, or
  // both, as `both` says; a new reference in slot 0 before the last two.
  const std::vector<int> both = {1, 0, 0, 1, 0, -1, 0};  // -1: the new reference
  add(&s, enc->encode_placed_reference(cams[0], 0, 0, false), cams[0]);
  add(&s, enc->encode_placed_reference(cams[8], 8, 1, true), cams[8]);
  std::vector<const Camera*> held = {&cams[0], &cams[8]};
  for (size_t k = 0; k < both.size(); ++k) {
    const uint32_t n = static_cast<uint32_t>(k + 1);
    if (both[k] < 0) {
      add(&s, enc->encode_placed_reference(cams[n], n, 0, false), cams[n]);
      held[0] = &cams[n];
      continue;
    }
    const ReferenceChoice c = choose_references(held, cams[n], center, 0, 2);
    ASSERT_EQ(c.slots.size(), 2u);
    const std::vector<uint8_t> slots(c.slots.begin(), c.slots.begin() + (both[k] ? 2 : 1));
    add(&s, enc->encode_predicted_from(cams[n], n, slots), cams[n]);
  }
  const std::vector<DecodedFrame> plain = decode_plainly(s);

  Decoder dec;
  ASSERT_TRUE(dec.set_sequence_header(s.header).ok());
  uint64_t offset = s.header.size();
  for (size_t k = 0; k < s.records.size(); ++k) {
    const std::string where = "record " + std::to_string(k);
    const bool second = dec.walks_second_ahead();
    const uint64_t run = dec.walks_run_ahead();
    ASSERT_TRUE(dec.predict(s.cameras[k], 0).ok());
    if (k >= 2) {  // both slots held: the nearest, and the second only while it is named
      EXPECT_EQ(dec.walks_run_ahead() - run, second ? 2u : 1u) << where;
    }
    DecodedFrame f;
    ASSERT_TRUE(dec.decode_frame(s.records[k], offset, &f).ok()) << where;
    offset += s.records[k].size();
    EXPECT_EQ(f.color.pixels, plain[k].color.pixels) << where;
    if (k >= 2) {
      const int b = both[k - 2];
      EXPECT_EQ(dec.walks_second_ahead(), b != 0) << where;  // stored (-1) or named both (1)
      if (b >= 0) {
        EXPECT_EQ(f.predicted_walks, second ? 1 + b : 1) << where;  // else walked here
      }
    }
  }
}

TEST(Prediction, RefusesWhatNoRecordCarries) {
  const Stream s = derived_reference_stream();
  Decoder dec;
  const Camera cam = s.cameras[0];
  EXPECT_EQ(dec.predict(cam, 6).code(), StatusCode::kInvalidArgument);  // no header yet
  ASSERT_TRUE(dec.set_sequence_header(s.header).ok());
  EXPECT_TRUE(dec.predict(cam, 6).ok());  // no reference yet: nothing to walk
  EXPECT_EQ(dec.kept_walks(), 0u);
  Camera wrong_size = cam;
  wrong_size.width = kW + 1;
  EXPECT_EQ(dec.predict(wrong_size, 6).code(), StatusCode::kInvalidArgument);
  Camera not_finite = cam;
  not_finite.position.y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(dec.predict(not_finite, 6).code(), StatusCode::kInvalidArgument);
  Camera skewed = cam;
  skewed.up = skewed.up * 1.01;
  EXPECT_EQ(dec.predict(skewed, 6).code(), StatusCode::kInvalidArgument);
  Camera far = cam;
  far.position.z = 2e12;
  EXPECT_EQ(dec.predict(far, 6).code(), StatusCode::kInvalidArgument);
  DecodedFrame f;
  ASSERT_TRUE(dec.decode_frame(s.records[0], s.header.size(), &f).ok());
  EXPECT_TRUE(dec.predict(s.cameras[1], 6).ok());
  EXPECT_EQ(dec.kept_walks(), 1u);
  EXPECT_TRUE(dec.predict(s.cameras[1], 6).ok());  // kept already: not walked again
  EXPECT_EQ(dec.kept_walks(), 1u);
  // A new stream drops every kept walk.
  ASSERT_TRUE(dec.set_sequence_header(s.header).ok());
  EXPECT_EQ(dec.kept_walks(), 0u);
}

}  // namespace
}  // namespace ibrac
