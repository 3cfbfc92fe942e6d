// finish_reference's fast paths against their plain twins (and derive_reference_taking, the
// decoder's swap of a P-frame's buffers into its reference, against derive_reference's copy): the
// inverse depths from a table of every code against code_to_inv_depth per pixel, the
// block-at-a-time pyramid against build_max_pyramid_plain, bit for bit, on odd sizes, with reused
// storage and with NaNs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "decoder/predicted_frame.h"
#include "decoder/reference.h"
#include "decoder/row_pool.h"

namespace ibrac {
namespace {

const Rgb8 kBackground{10, 20, 30};
const Aabb kBounds{{-1, -1, -1}, {1, 1, 1}};

bool same_reference(const Reference& a, const Reference& b);

Reference random_reference(int w, int h, int depth_bits, uint32_t seed) {
  std::mt19937 rng(seed);
  Reference r;
  r.camera = look_at({0.3, 0.2, 4}, {0, 0, 0}, {0, 1, 0}, w, w, h);
  r.color = ColorImage(w, h, kBackground);
  r.depth_code.resize(static_cast<size_t>(w) * h);
  const uint32_t max_code = (1u << depth_bits) - 1u;
  for (size_t i = 0; i < r.depth_code.size(); ++i) {
    const uint32_t k = rng() % 4;  // background, translucent, or a surface
    r.depth_code[i] = k == 0 ? 0 : static_cast<uint16_t>(1 + rng() % max_code);
    if (k == 1) r.depth_code[i] = 0, r.color.pixels[i] = Rgb8{1, 2, 3};
  }
  return r;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expect_plain_pyramid(const Reference& fast) {
  Reference plain = fast;
  build_max_pyramid_plain(&plain);
  ASSERT_EQ(fast.max_inv.size(), plain.max_inv.size());
  EXPECT_EQ(fast.max_inv_width, plain.max_inv_width);
  for (size_t l = 0; l < plain.max_inv.size(); ++l)
    EXPECT_TRUE(same_bits(fast.max_inv[l], plain.max_inv[l])) << "level " << l;
}

TEST(FinishReference, FastPathsEqualThePlainDefinitionsBitForBit) {
  const int sizes[][2] = {{1, 1}, {2, 1}, {1, 3}, {37, 23}, {64, 64}, {93, 40}, {130, 67}};
  for (int depth_bits : {8, 12}) {
    for (const auto& s : sizes) {
      SCOPED_TRACE(testing::Message() << s[0] << "x" << s[1] << ", " << depth_bits << " bits");
      Reference r = random_reference(s[0], s[1], depth_bits, s[0] * 131 + s[1]);
      finish_reference(kBounds, kBackground, depth_bits, &r);
      const DepthMapping m = depth_mapping_for(r.camera, kBounds, depth_bits);
      std::vector<double> direct(r.depth_code.size());
      for (size_t i = 0; i < direct.size(); ++i) direct[i] = code_to_inv_depth(m, r.depth_code[i]);
      EXPECT_TRUE(same_bits(r.inv_depth, direct));
      for (size_t i = 0; i < direct.size(); ++i)
        EXPECT_EQ(r.translucent[i], r.depth_code[i] == 0 && r.color.pixels[i] != kBackground);
      expect_plain_pyramid(r);
    }
  }
}

TEST(FinishReference, ReusedStorageGivesWhatAFreshReferenceGives) {
  Reference reused = random_reference(130, 67, 12, 7);
  finish_reference(kBounds, kBackground, 12, &reused);
  const Reference next = random_reference(37, 23, 12, 8);
  reused.camera = next.camera;
  reused.color = next.color;
  reused.depth_code = next.depth_code;
  finish_reference(kBounds, kBackground, 12, &reused);
  Reference fresh = next;
  finish_reference(kBounds, kBackground, 12, &fresh);
  EXPECT_TRUE(same_bits(reused.inv_depth, fresh.inv_depth));
  EXPECT_EQ(reused.translucent, fresh.translucent);
  EXPECT_EQ(reused.max_inv_width, fresh.max_inv_width);
  for (size_t l = 0; l < fresh.max_inv.size(); ++l)
    EXPECT_TRUE(same_bits(reused.max_inv[l], fresh.max_inv[l])) << "level " << l;
}

// finish_reference split over rows (the decoder's, for I-frames and kept P-frames) against the
// one-thread finish_reference, which the test above holds to the plain definitions: sizes with
// a partial last band, with and without the table of codes, into fresh and reused storage.
TEST(FinishReference, SplitOverRowsEqualsTheOneThreadFinish) {
  RowPool pool(3);
  const std::vector<std::pair<std::string, RowRunner>> runners = {
      {"1 thread", RowRunner(1)},
      {"2 threads", RowRunner(2)},
      {"5 threads", RowRunner(5)},
      {"a pool of 3", RowRunner(pool.runner())}};
  const int sizes[][2] = {{1, 1}, {3, 2}, {37, 23}, {64, 64}, {93, 40}, {130, 67}, {200, 129}};
  for (int depth_bits : {8, 12}) {
    for (const auto& s : sizes) {
      Reference want = random_reference(s[0], s[1], depth_bits, s[0] * 7 + s[1]);
      Reference base = want;
      finish_reference(kBounds, kBackground, depth_bits, &want);
      for (const auto& [name, rows] : runners) {
        SCOPED_TRACE(testing::Message()
                     << s[0] << "x" << s[1] << ", " << depth_bits << " bits, " << name);
        Reference fresh = base;
        finish_reference(kBounds, kBackground, depth_bits, &fresh, rows);
        EXPECT_TRUE(same_reference(fresh, want));
        Reference reused = random_reference(150, 90, 12, 9);
        finish_reference(kBounds, kBackground, 12, &reused);
        reused.camera = base.camera;
        reused.color = base.color;
        reused.depth_code = base.depth_code;
        finish_reference(kBounds, kBackground, depth_bits, &reused, rows);
        EXPECT_TRUE(same_reference(reused, want));
      }
    }
  }
}

TEST(FinishReference, PyramidFoldsNaNsAndNegativesAsThePlainLoop) {
  // Not from a valid mapping, but the fold must not depend on what the values are.
  Reference r = random_reference(45, 31, 8, 3);
  r.inv_depth.assign(r.depth_code.size(), 0.0);
  r.translucent.assign(r.depth_code.size(), 0);
  std::mt19937 rng(5);
  const double odd[] = {std::numeric_limits<double>::quiet_NaN(), -1.0, -0.0, 2.5,
                        std::numeric_limits<double>::infinity(),  0.25};
  for (double& v : r.inv_depth) v = odd[rng() % 6];
  build_max_pyramid(&r);
  expect_plain_pyramid(r);
}

bool same_reference(const Reference& a, const Reference& b) {
  bool same = a.frame_number == b.frame_number && a.camera == b.camera &&
              a.color.width == b.color.width && a.color.height == b.color.height &&
              a.color.pixels == b.color.pixels && a.depth_code == b.depth_code &&
              same_bits(a.inv_depth, b.inv_depth) && a.translucent == b.translucent &&
              a.view_dependent == b.view_dependent && a.max_inv_width == b.max_inv_width &&
              a.max_inv.size() == b.max_inv.size();
  for (size_t l = 0; same && l < a.max_inv.size(); ++l)
    same = same_bits(a.max_inv[l], b.max_inv[l]);
  return same;
}

TEST(DeriveReference, TakingTheFramesBuffersEqualsCopyingThem) {
  Reference ref = random_reference(93, 40, 12, 11);
  finish_reference(kBounds, kBackground, 12, &ref);
  const WalkParams params{kBounds, 0.05, kBackground, 12, 0};
  const Camera moved = look_at({0.5, 0.1, 4}, {0, 0, 0}, {0, 1, 0}, 93, 93, 40);
  for (bool view_dependent : {false, true}) {
    PredictedFrame pf;
    prepare_predicted_frame(ref, params, moved, true, RowRunner(1), &pf);
    if (view_dependent) pf.view_dependent.assign(pf.depth_code.size(), 1);
    Reference copied;
    derive_reference(pf, 7, moved, params, &copied);
    // Into a reference that holds another frame's storage, as the decoder's spare does.
    Reference taken = random_reference(37, 23, 12, 12);
    finish_reference(kBounds, kBackground, 12, &taken);
    derive_reference_taking(&pf, 7, moved, params, &taken);
    EXPECT_TRUE(same_reference(taken, copied)) << "view-dependent " << view_dependent;
  }
}

}  // namespace
}  // namespace ibrac
