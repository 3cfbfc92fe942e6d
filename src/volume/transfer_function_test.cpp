#include "volume/transfer_function.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace ibrac {
namespace {

TEST(TransferFunction, EveryPresetLoads) {
  for (const std::string& name : TransferFunction::preset_names()) {
    StatusOr<TransferFunction> tf = TransferFunction::preset(name);
    ASSERT_TRUE(tf.ok()) << name << ": " << tf.status().message();
    EXPECT_EQ(tf->name(), name);
    EXPECT_EQ(tf->evaluate(0.0).a, 0.0) << name << ": air must be transparent";
  }
  EXPECT_EQ(TransferFunction::preset("no-such").status().code(), StatusCode::kNotFound);
}

TEST(TransferFunction, InterpolatesLinearlyAndHoldsTheEnds) {
  auto tf = TransferFunction::from_points(
                "t", {{0.2, 0, 0, 0, 0}, {0.6, 1, 0.5, 0, 0.8}, {0.6, 0, 0, 1, 0.1}})
                .value();
  EXPECT_DOUBLE_EQ(tf.evaluate(0.0).a, 0.0);
  EXPECT_DOUBLE_EQ(tf.evaluate(0.4).a, 0.4);
  EXPECT_DOUBLE_EQ(tf.evaluate(0.4).g, 0.25);
  // Two points at 0.6 make a step; the later one holds from 0.6 on.
  EXPECT_DOUBLE_EQ(tf.evaluate(0.6).b, 1.0);
  EXPECT_DOUBLE_EQ(tf.evaluate(0.9).a, 0.1);
  EXPECT_DOUBLE_EQ(tf.evaluate(1.7).a, 0.1);
}

TEST(TransferFunction, ParsesTextAndRoundTrips) {
  const std::string text =
      "# skin and bone\n"
      "\n"
      "0.0 0 0 0 0\n"
      "  0.3, 0.9, 0.6, 0.5, 0.02   # skin\n"
      "1 1 1 1 0.7\r\n"
      "gradient 0.01 0.05\n";
  StatusOr<TransferFunction> tf = TransferFunction::parse(text, "skin.tf");
  ASSERT_TRUE(tf.ok()) << tf.status().message();
  ASSERT_EQ(tf->points().size(), 3u);
  EXPECT_DOUBLE_EQ(tf->points()[1].r, 0.9);
  EXPECT_TRUE(tf->has_gradient_ramp());
  EXPECT_DOUBLE_EQ(tf->gradient_hi(), 0.05);
  StatusOr<TransferFunction> again = TransferFunction::parse(tf->to_text(), "again");
  ASSERT_TRUE(again.ok()) << again.status().message();
  ASSERT_EQ(again->points().size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again->points()[i].value, tf->points()[i].value);
    EXPECT_EQ(again->points()[i].a, tf->points()[i].a);
  }
  EXPECT_EQ(again->gradient_lo(), 0.01);
}

void expect_parse_error(const std::string& text, const std::string& needle) {
  StatusOr<TransferFunction> tf = TransferFunction::parse(text, "bad.tf");
  ASSERT_FALSE(tf.ok()) << text;
  EXPECT_EQ(tf.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(tf.status().message().find(needle), std::string::npos) << tf.status().message();
  EXPECT_EQ(tf.status().message().find('\n'), std::string::npos);
}

TEST(TransferFunction, RejectsBadText) {
  expect_parse_error("0 0 0 0 0\n0.5 1 1 1\n", "bad.tf:2: expected 5 numbers");
  expect_parse_error("0 0 0 0 0\n1.5 1 1 1 1\n", "bad.tf:2: value 1.5 is outside [0, 1]");
  expect_parse_error("0 0 0 0 2\n", "bad.tf:1: a 2 is outside");
  expect_parse_error("0.5 0 0 0 0\n0.4 1 1 1 1\n", "must not decrease");
  expect_parse_error("0 0 0 zero 0\n", "\"zero\" is not a number");
  expect_parse_error("# nothing\n\n", "no control points");
  expect_parse_error("0 0 0 0 0\ngradient 0.1\n", "bad.tf:2: expected \"gradient lo hi\"");
  expect_parse_error("0 0 0 0 0\ngradient 0.2 0.1\n", "lo < hi");
  expect_parse_error("0 0 0 0 nan\n", "outside [0, 1]");
}

TEST(TransferFunction, LoadsFilesAndNamesMissingOnes) {
  const std::string path =
      (std::filesystem::path(testing::TempDir()) / "ibrac_tf_test.tf").string();
  {
    std::ofstream out(path);
    out << "0 0 0 0 0\n1 1 0 0 0.5\n";
  }
  StatusOr<TransferFunction> tf = TransferFunction::load(path);
  ASSERT_TRUE(tf.ok()) << tf.status().message();
  EXPECT_DOUBLE_EQ(tf->evaluate(0.5).a, 0.25);
  std::remove(path.c_str());
  const Status missing = TransferFunction::load(path).status();
  EXPECT_EQ(missing.code(), StatusCode::kNotFound);
  EXPECT_NE(missing.message().find("ibrac_tf_test.tf"), std::string::npos);
}

TEST(TransferFunction, AutomaticMakesAirTransparentAndTissueVisible) {
  // Bimodal data: 70% air near 0.02, 30% tissue near 0.4.
  VolumeGrid g;
  g.dims[0] = 100;
  g.dims[1] = g.dims[2] = 10;
  for (int i = 0; i < 10000; ++i) g.values.push_back(i % 10 < 7 ? 0.02f : 0.4f + (i % 3) * 0.01f);
  const TransferFunction tf = TransferFunction::automatic(g);
  EXPECT_EQ(tf.name(), "auto");
  EXPECT_EQ(tf.evaluate(0.02).a, 0.0);
  EXPECT_GT(tf.evaluate(0.4).a, 0.05);
}

TEST(TransferFunction, ResolvesAutoPresetsAndFiles) {
  VolumeGrid g;
  g.dims[0] = g.dims[1] = g.dims[2] = 1;
  g.values = {0.5f};
  EXPECT_EQ(resolve_transfer_function("auto", g, "builtin")->name(), "builtin");
  EXPECT_EQ(resolve_transfer_function("auto", g, "")->name(), "auto");
  EXPECT_EQ(resolve_transfer_function("ct-bone", g, "")->name(), "ct-bone");
  EXPECT_EQ(resolve_transfer_function("missing.tf", g, "").status().code(), StatusCode::kNotFound);
}

}  // namespace
// `ibrac tf show` prints to_text(); --tf FILE must read back the very same function.
TEST(TransferFunctionTest, EveryPresetRoundTripsThroughText) {
  for (const std::string& name : TransferFunction::preset_names()) {
    SCOPED_TRACE(name);
    EXPECT_FALSE(TransferFunction::preset_description(name).empty());
    StatusOr<TransferFunction> tf = TransferFunction::preset(name);
    ASSERT_TRUE(tf.ok());
    StatusOr<TransferFunction> back = TransferFunction::parse(tf->to_text(), name + ".tf");
    ASSERT_TRUE(back.ok()) << back.status().message();
    ASSERT_EQ(back->points().size(), tf->points().size());
    for (size_t i = 0; i < tf->points().size(); ++i) {
      const TfPoint &a = tf->points()[i], &b = back->points()[i];
      EXPECT_EQ(a.value, b.value);
      EXPECT_EQ(a.r, b.r);
      EXPECT_EQ(a.g, b.g);
      EXPECT_EQ(a.b, b.b);
      EXPECT_EQ(a.a, b.a);
    }
    EXPECT_EQ(back->gradient_lo(), tf->gradient_lo());
    EXPECT_EQ(back->gradient_hi(), tf->gradient_hi());
  }
}

TEST(TransferFunctionTest, UnknownNamesListThePresets) {
  for (const Status& s : {TransferFunction::preset("hot").status(),
                          TransferFunction::load("/nonexistent/hot").status()}) {
    EXPECT_FALSE(s.ok());
    for (const std::string& name : TransferFunction::preset_names())
      EXPECT_NE(s.message().find(name), std::string::npos) << s.message();
  }
}

}  // namespace ibrac

namespace ibrac {
namespace {

// The histogram counts every voxel once, in the bin of its nearest level i / 255.
TEST(ValueHistogram, CountsEachVoxelInItsNearestBin) {
  VolumeGrid g;
  g.dims[0] = 5;
  g.dims[1] = 1;
  g.dims[2] = 1;
  g.values = {0.0f, 1.0f, 0.5f, 0.5f / 255.0f - 1e-4f, 128.0f / 255.0f};
  const std::vector<double> h = value_histogram(g);
  ASSERT_EQ(h.size(), static_cast<size_t>(kHistogramBins));
  double total = 0;
  for (double c : h) total += c;
  EXPECT_EQ(total, 5);
  EXPECT_EQ(h[0], 2);    // 0 and just below half a level
  EXPECT_EQ(h[255], 1);  // 1
  EXPECT_EQ(h[128], 2);  // 0.5 rounds up to 128, and 128/255
}

}  // namespace
}  // namespace ibrac
