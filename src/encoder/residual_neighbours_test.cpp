// The residual's neighbours from the bits finish_predicted_frame works out in parallel
// (ResidualFrame::known_neighbours) against the plain test of bounds and `known` per neighbour
// as the residual goes: the same bytes when coding, the same pixels when decoding, bit for bit,
// on P-frames of a random reference with and without depth, lossless and near-lossless.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "decoder/predicted_frame.h"
#include "decoder/range_coder.h"
#include "decoder/residual_codec.h"
#include "decoder/synthetic_reference_test_util.h"
#include "encoder/range_encoder.h"

namespace ibrac {
namespace {

const Rgb8 kBackground{10, 20, 30};
const Aabb kBounds{{-1, -1, -1}, {1, 1, 1}};

Reference random_reference(int w, int h, uint32_t seed) {
  return testing::random_depth_reference(w, h, seed, kBackground, 4);
}

struct Coded {
  std::vector<uint8_t> bytes;
  std::vector<Rgb8> color;
  std::vector<uint16_t> depth;
};

// Codes (truth given) or decodes (`bytes` given) the residual of a copy of `pf`, with or without
// the frame's known_neighbours.
Coded code(PredictedFrame pf, bool with_bits, const std::vector<Rgb8>& truth,
           const std::vector<uint16_t>& true_depth, int near, const std::vector<uint8_t>* bytes) {
  ResidualFrame f = pf.residual_frame(kBackground);
  if (!with_bits) f.known_neighbours = nullptr;
  Coded out;
  if (bytes) {
    RangeDecoder dec(bytes->data(), bytes->size());
    EXPECT_TRUE(code_residual(dec, f, pf.extraction.possible_hits, {}, {}, near));
    EXPECT_FALSE(dec.failed());
  } else {
    RangeEncoder enc;
    EXPECT_TRUE(code_residual(enc, f, pf.extraction.possible_hits, truth, true_depth, near));
    out.bytes = enc.finish();
  }
  out.color = pf.extraction.color.pixels;
  out.depth = pf.depth_code;
  return out;
}

TEST(ResidualNeighbours, TheParallelBitsCodeAndDecodeAsThePlainTests) {
  const int sizes[][2] = {{13, 9}, {93, 40}, {130, 67}};
  for (const auto& s : sizes) {
    const Reference ref = random_reference(s[0], s[1], s[0] + s[1]);
    const WalkParams params{kBounds, 0.05, kBackground, 12, 0};
    const Camera moved = look_at({0.6, 0.1, 3.9}, {0, 0, 0}, {0, 1, 0}, s[0], s[0], s[1]);
    for (const bool with_depth : {false, true}) {
      PredictedFrame pf;
      prepare_predicted_frame(ref, params, moved, with_depth, 2, &pf);
      const std::vector<uint32_t>& hits = pf.extraction.possible_hits;
      ASSERT_FALSE(hits.empty());
      std::mt19937 rng(7);
      std::vector<Rgb8> truth(hits.size());
      std::vector<uint16_t> true_depth(with_depth ? hits.size() : 0);
      for (size_t k = 0; k < hits.size(); ++k) {
        // Repeated colours (the copy mode) and noise (the prediction).
        truth[k] = rng() % 2 ? Rgb8{static_cast<uint8_t>(rng() % 4 * 60), 80, 90}
                             : Rgb8{static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng()), 7};
        if (with_depth) true_depth[k] = static_cast<uint16_t>(rng() % 3 ? 1 + rng() % 4000 : 0);
      }
      for (const int near : {0, 2}) {
        SCOPED_TRACE(::testing::Message()
                     << s[0] << "x" << s[1] << (with_depth ? " depth" : "") << " near " << near);
        const Coded plain = code(pf, false, truth, true_depth, near, nullptr);
        const Coded bits = code(pf, true, truth, true_depth, near, nullptr);
        EXPECT_EQ(bits.bytes, plain.bytes);
        EXPECT_TRUE(bits.color == plain.color);
        const Coded decoded = code(pf, true, {}, {}, near, &plain.bytes);
        EXPECT_TRUE(decoded.color == plain.color);
        if (with_depth) {
          EXPECT_EQ(decoded.depth, plain.depth);
        }
      }
    }
  }
}

}  // namespace
}  // namespace ibrac
