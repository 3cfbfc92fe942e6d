// The second reference's policy (second_reference.h): the rule's decisions on given costs, the
// running estimates, and streams encoded under each policy: the records list what the policy
// chose, and a decoder shows exactly the encoder's frames.
#include "encoder/second_reference.h"

#include <gtest/gtest.h>

#include "decoder/decoder.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "encoder/references_ahead.h"
#include "encoder/two_reference_stream_test_util.h"
#include "scene/camera_path.h"

namespace ibrac {
namespace {

TEST(SecondReference, NamesParse) {
  for (SecondReference p :
       {SecondReference::kAlways, SecondReference::kNever, SecondReference::kWhenItPays}) {
    SecondReference q =
        p == SecondReference::kNever ? SecondReference::kAlways : SecondReference::kNever;
    ASSERT_TRUE(parse_second_reference(second_reference_name(p), &q));
    EXPECT_EQ(q, p);
  }
  SecondReference q = SecondReference::kNever;
  EXPECT_FALSE(parse_second_reference("sometimes", &q));
  EXPECT_EQ(q, SecondReference::kNever);
}

TEST(SecondReference, WalkCostGrowsWithTheViewChangeAsRiBenchMeasured) {
  EXPECT_DOUBLE_EQ(walk_cost_shape(2), 39);
  EXPECT_DOUBLE_EQ(walk_cost_shape(10), 57);
  EXPECT_DOUBLE_EQ(walk_cost_shape(30), 171);
  EXPECT_DOUBLE_EQ(walk_cost_shape(6), 48);    // between 2 and 10
  EXPECT_DOUBLE_EQ(walk_cost_shape(40), 228);  // the last slope, 5.7 a degree
  EXPECT_DOUBLE_EQ(walk_cost_shape(-1), 35);   // a view change is never negative
  for (double d = 0; d < 60; d += 0.5) EXPECT_LT(walk_cost_shape(d), walk_cost_shape(d + 0.5));
}

// Costs as a session would have measured them: R_M `rm_us` microseconds and `bytes` a possible
// hit, a second that settles `share` of the first's possible hits at exactly the shape's walk
// cost.
SecondReferenceCosts measured(double rm_us, double share, double bytes = 0) {
  SecondReferenceCosts c;
  c.observe_render(rm_us * 1e-3 * 1000, static_cast<size_t>(bytes * 1000), 1000);
  SecondReferenceInputs in;
  in.first_degrees = 2;
  in.second_degrees = 10;
  in.first_walk_ms = 39;
  in.first_possible_hits = 1000;
  c.observe_second(in, 57, static_cast<uint32_t>(1000 * (1 - share) + 0.5));
  return c;
}

TEST(SecondReference, UnmeasuredCostsListTheSecondSoThatItIsMeasured) {
  SecondReferenceInputs in{2, 10, 10, 100};
  EXPECT_TRUE(second_reference_pays(in, SecondReferenceCosts{}));
  SecondReferenceCosts only_render;
  only_render.observe_render(10, 300, 1000);
  EXPECT_TRUE(second_reference_pays(in, only_render));
}

TEST(SecondReference, PaysWhenTheRenderItSavesOutweighsTwoWalks) {
  const SecondReferenceCosts c = measured(2.0, 0.5);  // 2 us a hit, half of them settled
  EXPECT_DOUBLE_EQ(c.rm_ms_per_hit(), 0.002);
  EXPECT_DOUBLE_EQ(c.settled_share(), 0.5);
  EXPECT_DOUBLE_EQ(c.walk_scale(), 1.0);
  // First walk 10 ms at 2 degrees; the second at 10 degrees: 10 * 57 / 39 = 14.6 ms, twice
  // (server and client) 29.2 ms; each first possible hit saves 0.5 * 2 us = 1 us.
  SecondReferenceInputs in{2, 10, 10, 0};
  EXPECT_NEAR(second_walk_estimate_ms(in, c), 10.0 * 57 / 39, 1e-9);
  in.first_possible_hits = 29000;
  EXPECT_FALSE(second_reference_pays(in, c));
  in.first_possible_hits = 29500;
  EXPECT_TRUE(second_reference_pays(in, c));
  EXPECT_NEAR(second_saving_estimate_ms(in, c), 29.5, 1e-9);
  // The same hits, the second farther: its walk costs more, and it no longer pays.
  in.second_degrees = 12;
  EXPECT_FALSE(second_reference_pays(in, c));
}

TEST(SecondReference, TheBytesItSavesCountAtTheirWeight) {
  // 1 byte a hit at 0.005 ms a byte: 5 us a hit more, so with half settled each first
  // possible hit saves 0.5 * (2 + 5) us = 3.5 us against the same 29.2 ms of walks.
  ASSERT_DOUBLE_EQ(kByteWeightMs, 0.005);
  const SecondReferenceCosts c = measured(2.0, 0.5, 1.0);
  EXPECT_DOUBLE_EQ(c.bytes_per_hit(), 1.0);
  SecondReferenceInputs in{2, 10, 10, 8300};
  EXPECT_NEAR(second_saving_estimate_ms(in, c), 8300 * 0.5 * (0.002 + kByteWeightMs * 1.0), 1e-9);
  EXPECT_FALSE(second_reference_pays(in, c));
  in.first_possible_hits = 8400;
  EXPECT_TRUE(second_reference_pays(in, c));
  EXPECT_FALSE(second_reference_pays(in, measured(2.0, 0.5)));  // the same without bytes
}

TEST(SecondReference, EstimatesFollowTheSession) {
  SecondReferenceCosts c = measured(2.0, 0.5);
  // A second walk twice as slow as the shape says: walk_scale moves toward 2.
  SecondReferenceInputs in{2, 10, 39, 1000};
  c.observe_second(in, 2 * 57, 500);
  EXPECT_NEAR(c.walk_scale(), 1.3, 1e-12);
  EXPECT_NEAR(second_walk_estimate_ms(in, c), 1.3 * 57, 1e-9);
  c.observe_render(4.0, 0, 1000);  // 4 us a hit
  EXPECT_NEAR(c.rm_ms_per_hit(), 0.002 + 0.3 * 0.002, 1e-15);
  c.observe_render(100.0, 50, 0);  // no hits: no sample
  EXPECT_NEAR(c.rm_ms_per_hit(), 0.0026, 1e-15);
  c.observe_second(in, 57, 1000);  // settled nothing
  EXPECT_NEAR(c.settled_share(), 0.5 * 0.7, 1e-12);
}

// The latch h54 found under load (docs/results.md): one second walk slowed by descheduling made
// walk_scale so large that the second was never listed, hence never measured again.
TEST(SecondReference, ASlowedWalkDoesNotSwitchTheSecondOffForGood) {
  // 300 us of R_M a hit, half of them settled: 150 ms saved against 2 x 57 ms of walks.
  SecondReferenceCosts c = measured(300.0, 0.5);
  SecondReferenceInputs in{2, 10, 39, 1000};
  EXPECT_TRUE(second_reference_pays(in, c));
  c.observe_second(in, 100 * 57, 500);  // descheduled: 100 times the shape's walk
  EXPECT_NEAR(c.walk_scale(), 1 + 0.3 * 99, 1e-9);
  EXPECT_FALSE(second_reference_pays(in, c));
  // Left out, it is measured again after kRemeasureAfter offers in a row, and a normal walk
  // then brings the estimate back at once.
  for (int k = 1; k < SecondReferenceCosts::kRemeasureAfter; ++k) {
    c.observe_declined();
    EXPECT_FALSE(second_reference_pays(in, c)) << k;
  }
  c.observe_declined();
  EXPECT_TRUE(second_reference_pays(in, c));
  c.observe_second(in, 57, 500);
  EXPECT_NEAR(c.walk_scale(), 1.0, 1e-12);
  EXPECT_FALSE(c.due_for_measurement());
  EXPECT_TRUE(second_reference_pays(in, c));  // listed again on its merits
  // A slower walk still moves the estimate only part of the way.
  c.observe_second(in, 2 * 57, 500);
  EXPECT_NEAR(c.walk_scale(), 1.3, 1e-12);
}

// Encoded with two references around each window (as `ibrac encode --references 2`), under
// `policy`; frames in stream order.
using PolicyStream = testing::TwoReferenceStream;

PolicyStream encode_with(SecondReference policy, int frames) {
  auto renderer = make_builtin_mesh(testing::fast_settings().mesh);
  PathSpec spec;
  spec.frames = frames;
  spec.step_degrees = 3.0;
  const auto cams = *make_camera_path(spec, renderer->bounds(), 64, 48);
  EncoderConfig cfg;
  cfg.max_references = 2;
  cfg.second_reference = policy;
  auto enc = std::move(Encoder::create(renderer, 64, 48, cfg).value());
  return testing::code_two_reference_stream(*enc, cams, 7.6);
}

// Decodes `s`, checking every frame against the encoder's; the references each record names.
std::vector<size_t> decode_and_count_references(const PolicyStream& s) {
  Decoder dec;
  EXPECT_TRUE(dec.set_sequence_header(s.file).ok());
  std::vector<size_t> named;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    const std::span<const uint8_t> rec(s.file.data() + s.offsets[k], s.frames[k].record.size());
    DecodedFrame f;
    const Status st = dec.decode_frame(rec, s.offsets[k], &f);
    EXPECT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(f.color.pixels, s.frames[k].derived.pixels) << "record " << k;
    FrameHeader fh;
    EXPECT_TRUE(parse_frame_record(rec, s.offsets[k], dec.header(), &fh).ok());
    named.push_back(fh.references.size());
    if (s.frames[k].stats.type == FrameType::kPredicted) {
      EXPECT_EQ(fh.references.size(), s.frames[k].stats.references) << "record " << k;
    }
  }
  return named;
}

TEST(SecondReference, EachPolicyListsWhatItChoseAndDecodesToTheEncodersFrames) {
  const PolicyStream always = encode_with(SecondReference::kAlways, 9);
  const PolicyStream never = encode_with(SecondReference::kNever, 9);
  const PolicyStream pays = encode_with(SecondReference::kWhenItPays, 9);
  const std::vector<size_t> a = decode_and_count_references(always);
  const std::vector<size_t> n = decode_and_count_references(never);
  const std::vector<size_t> p = decode_and_count_references(pays);
  ASSERT_EQ(a.size(), always.steps.size());
  size_t offered = 0, first_listed_by_pays = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    if (always.steps[k].kind != CodingStep::Kind::kPredicted) continue;
    EXPECT_EQ(a[k], always.steps[k].slots.size()) << k;  // as offered
    EXPECT_EQ(n[k], 1u) << k;                            // the nearest alone
    EXPECT_EQ(never.frames[k].stats.offered_references, always.steps[k].slots.size()) << k;
    if (always.steps[k].slots.size() == 2) {
      ++offered;
      EXPECT_GT(always.frames[k].stats.reference_degrees[1],
                always.frames[k].stats.reference_degrees[0]);
      // The first walk's possible hits are the same whatever follows; the second settles some.
      EXPECT_EQ(always.frames[k].stats.first_possible_hits,
                never.frames[k].stats.first_possible_hits);
      EXPECT_LE(always.frames[k].stats.residual_pixels, never.frames[k].stats.residual_pixels);
      if (!first_listed_by_pays++) {
        EXPECT_EQ(p[k], 2u) << "nothing measured yet: listed";
      }
    }
    // A policy's frame is the frame of its list given up front.
    const EncodedFrame& same_list = p[k] == 2 ? always.frames[k] : never.frames[k];
    EXPECT_EQ(pays.frames[k].derived.pixels, same_list.derived.pixels) << k;
  }
  EXPECT_GE(offered, 4u);
}

}  // namespace
}  // namespace ibrac
