#include "volume/segment_table.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "volume/transfer_function.h"

namespace ibrac {
namespace {

constexpr int kBins = SegmentTable::kBins;

// Every entry of the lazy rows, bit for bit the plain construction's.
void expect_rows_match_plain(const SegmentTable& table, const std::string& what) {
  const std::vector<SegmentTable::Entry> plain = table.build_plain();
  ASSERT_EQ(plain.size(), static_cast<size_t>(kBins) * kBins);
  size_t mismatches = 0;
  for (int i = 0; i < kBins; ++i) {
    const SegmentTable::Entry* row = table.row(i);
    for (int j = 0; j < kBins; ++j) {
      const SegmentTable::Entry& want = plain[static_cast<size_t>(i) * kBins + j];
      if (std::memcmp(&row[j], &want, sizeof want) != 0 && mismatches++ < 5) {
        ADD_FAILURE() << what << ": entry [" << i << "][" << j << "] is (" << row[j].r << ", "
                      << row[j].g << ", " << row[j].b << ", " << row[j].a << "), plain (" << want.r
                      << ", " << want.g << ", " << want.b << ", " << want.a << ")";
      }
    }
  }
  EXPECT_EQ(mismatches, 0u) << what;
}

// Random control points: sorted values with repeats (steps), opacities including 0 and 1.
TransferFunction random_tf(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<TfPoint> points(1 + rng() % 9);
  for (TfPoint& p : points) {
    p.value = u(rng);
    p.r = u(rng);
    p.g = u(rng);
    p.b = u(rng);
    const uint32_t kind = rng() % 4;
    p.a = kind == 0 ? 0.0 : kind == 1 ? 1.0 : u(rng);
  }
  std::sort(points.begin(), points.end(),
            [](const TfPoint& a, const TfPoint& b) { return a.value < b.value; });
  if (points.size() > 2) points[2].value = points[1].value;  // a step
  return TransferFunction::from_points("random" + std::to_string(seed), points).value();
}

TEST(SegmentTable, LazyRowsMatchThePlainConstructionForEveryPreset) {
  for (const std::string& name : TransferFunction::preset_names()) {
    const TransferFunction tf = TransferFunction::preset(name).value();
    for (double step : {2.0 / 256, 2.0 / 160 * 0.5, 0.25}) {
      expect_rows_match_plain(*SegmentTable::create(tf, step),
                              name + " step " + std::to_string(step));
    }
  }
}

TEST(SegmentTable, LazyRowsMatchThePlainConstructionForRandomFunctions) {
  for (uint32_t seed = 1; seed <= 24; ++seed) {
    const double step = 1e-4 * (1 << (seed % 14));
    expect_rows_match_plain(*SegmentTable::create(random_tf(seed), step),
                            "random tf " + std::to_string(seed));
  }
}

TEST(SegmentTable, TransparentFunctionIsZeroEverywhere) {
  const auto table = SegmentTable::create(
      TransferFunction::from_points("clear", {{0.0, 1, 1, 1, 0.0}}).value(), 0.01);
  for (int i = 0; i < kBins; ++i) {
    for (int j = 0; j < kBins; ++j) EXPECT_EQ(table->row(i)[j].a, 0.0f);
  }
  expect_rows_match_plain(*table, "transparent");
}

TEST(SegmentTable, BuildsOnlyTheRowsAskedFor) {
  const auto table = SegmentTable::create(TransferFunction::preset("grayscale").value(), 0.01);
  EXPECT_EQ(table->rows_built(), 0);
  table->row(7);
  table->row(7);
  table->row(200);
  EXPECT_EQ(table->rows_built(), 2);
}

TEST(SegmentTable, RowsBuiltOnManyThreadsAtOnceMatchThePlainConstruction) {
  const auto table = SegmentTable::create(random_tf(99), 0.01);
  // Every thread asks for every row, each in its own order, so that threads meet on rows
  // being built.
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&table, t] {
      std::vector<int> order(kBins);
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), std::mt19937(t));
      float sum = 0;
      for (int i : order) sum += table->row(i)[kBins - 1 - i].a;
      EXPECT_GE(sum, 0.0f);
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(table->rows_built(), kBins);
  expect_rows_match_plain(*table, "eight threads");
}

TEST(SegmentTable, SharedWhileAliveForTheSameFunctionAndStep) {
  const TransferFunction tf = random_tf(5);
  const auto a = SegmentTable::shared(tf, 0.01);
  a->row(3);
  // The same values under another name share the table; its built rows with it.
  const auto b =
      SegmentTable::shared(TransferFunction::from_points("renamed", tf.points()).value(), 0.01);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(b->rows_built(), 1);
  EXPECT_NE(SegmentTable::shared(tf, 0.02).get(), a.get());
  EXPECT_NE(SegmentTable::shared(random_tf(6), 0.01).get(), a.get());
  EXPECT_NE(SegmentTable::create(tf, 0.01).get(), a.get());
}

TEST(SegmentTable, NotSharedOnceReleased) {
  const TransferFunction tf = random_tf(7);
  std::weak_ptr<const SegmentTable> first;
  {
    const auto a = SegmentTable::shared(tf, 0.01);
    a->row(1);
    first = a;
  }
  EXPECT_TRUE(first.expired());
  EXPECT_EQ(SegmentTable::shared(tf, 0.01)->rows_built(), 0);
}

}  // namespace
}  // namespace ibrac
