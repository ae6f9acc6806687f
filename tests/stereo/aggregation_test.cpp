// aggregate_costs_by_row hands over, row by row, exactly the sums aggregate_costs keeps with
// everything in 16 bits: for every plan (SGM 4/5/8/16, MGM), thread count (which decides the
// pass groups, whether a row waits in bytes, in 16-bit sums or not at all), penalty (whether L
// is stored in bytes) and L storage, every row once and bit for bit.

#include "diastereo/stereo/aggregation.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <random>
#include <vector>

#include "diastereo/stereo/census.hpp"
#include "synthetic_pair.hpp"

namespace diastereo::stereo {
namespace {

struct Volume {
  CensusImage left, right;
  std::unique_ptr<CostVolume> costs;
  DisparityWindows windows;
  int bits = 0;
};

// A noisy slanted pair with a NaN hole, so that border, no-data and per-pixel-window paths run.
Volume noisy_volume(bool per_pixel_windows) {
  test::Pair p = test::slanted_pair(97, 61, 6.3, 0.05, 5);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 4);
  for (ImageF* img : {&p.left, &p.right})
    for (float& v : img->values()) v += noise(rng);
  for (int y = 20; y < 30; ++y)
    for (int x = 40; x < 52; ++x) p.left(x, y) = NAN;
  Volume v;
  const CensusWindow window{5, 5};
  v.bits = census_bits(window);
  v.left = census_transform(p.left, window);
  v.right = census_transform(p.right, window);
  if (per_pixel_windows) {
    ImageF lo(97, 61, 1, 0.0f), hi(97, 61, 1, 0.0f);
    for (int y = 0; y < 61; ++y)
      for (int x = 0; x < 97; ++x) lo(x, y) = float(x % 5), hi(x, y) = float(12 + (x + y) % 7);
    v.windows = windows_from_bounds(lo, hi, 0, 18);
  } else {
    v.windows = uniform_windows(97, 61, 0, 18);
  }
  v.costs = std::make_unique<CostVolume>(census_cost_volume(v.left, v.right, v.bits, v.windows));
  return v;
}

// Runs both entry points and compares; returns how many rows came. The reference keeps L in
// 16 bits, on one thread.
int compare_rows(const Volume& v, const AggregationOptions& o, int threads) {
  AggregationOptions sixteen_bits = o;
  sixteen_bits.byte_storage = false;
  const AggregatedVolume whole = aggregate_costs(*v.costs, v.windows, sixteen_bits, {1, nullptr});
  const std::size_t row_values = static_cast<std::size_t>(whole.width) * whole.span;
  std::vector<std::atomic<int>> seen(whole.height);
  std::vector<int> differing(whole.height, 0), bad_pass_best(whole.height, 0);
  std::atomic<int> bad_thread{0};
  aggregate_costs_by_row(*v.costs, v.windows, o,
                         [&](const AggregatedRow& row) {
                           ++seen[row.y];
                           if (row.thread < 0 || row.thread >= threads) ++bad_thread;
                           differing[row.y] = std::memcmp(row.sums, whole.at(0, row.y),
                                                          row_values * sizeof(std::int16_t)) != 0;
                           // The passes' argmins of the row are final when it is handed over.
                           for (int r = 0; r < whole.passes; ++r)
                             for (int x = 0; x < whole.width; ++x)
                               bad_pass_best[row.y] += row.volume->best_of_pass(r, x, row.y) !=
                                                       whole.best_of_pass(r, x, row.y);
                         },
                         {threads, nullptr});
  int rows = 0;
  for (int y = 0; y < whole.height; ++y) {
    EXPECT_EQ(seen[y].load(), 1) << "row " << y << " handed over " << seen[y] << " times";
    EXPECT_EQ(differing[y], 0) << "row " << y << " differs from aggregate_costs";
    EXPECT_EQ(bad_pass_best[y], 0) << "row " << y << ": pass argmins not final";
    rows += seen[y];
  }
  EXPECT_EQ(bad_thread.load(), 0);
  return rows;
}

TEST(AggregationByRow, EveryRowOnceAndBitForBitWhateverThePlanAndThreads) {
  struct Plan {
    int paths, neighbours, p2;
  };
  // P2 = 115 is the largest with L in bytes at 24 census bits (24 + 2 · 115 = 254), 116 the
  // first without; L then reaches 139, and with per-pixel windows the jump 254. At P2 = 230
  // L fits a byte but the jump does not (bytes there fail this test with per-pixel windows).
  const Plan plans[] = {{4, 1, 32},  {5, 1, 32},   {8, 1, 32},  {16, 1, 32},
                        {8, 3, 32},  {4, 2, 32},   {8, 1, 200}, {8, 1, 115},
                        {5, 1, 116}, {16, 1, 115}, {8, 4, 115}, {8, 1, 230}};
  for (const bool per_pixel : {false, true}) {
    const Volume v = noisy_volume(per_pixel);
    for (const Plan& plan : plans)
      for (const int threads : {1, 2, 3, 4}) {
        SCOPED_TRACE(testing::Message() << "paths " << plan.paths << ", MGM neighbours "
                                        << plan.neighbours << ", P2 " << plan.p2 << ", threads "
                                        << threads << (per_pixel ? ", per-pixel windows" : ""));
        AggregationOptions o;
        o.paths = plan.paths, o.mgm_neighbours = plan.neighbours, o.p2 = plan.p2;
        EXPECT_EQ(compare_rows(v, o, threads), 61);
        o.byte_storage = false;
        EXPECT_EQ(compare_rows(v, o, threads), 61);
      }
  }
}

TEST(AggregationByRow, RowsWaitInTheNarrowestTypeTheirSumsFit) {
  const int census_5x5 = 24;
  AggregationOptions o;  // 8 paths, P2 = 32: a group of 4 passes sums to at most 4 · 56 = 224
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 1), 1);
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 2), 1);
  // Four groups of two: three of them, 6 · 56 = 336, wait for the last one.
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 4), 2);
  o.p2 = 40;  // 4 · (24 + 40) = 256: one over
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 2), 2);
  o.p2 = 39;
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 2), 1);
  o.p2 = 32, o.paths = 5;  // one raster sweep: on one thread each row goes as it is done
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 1), 0);
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 2), 1);
  o.paths = 16;  // column sweeps: the volume is completed first
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 1), 2);
  o.paths = 8, o.mgm_neighbours = 3;
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 1), 2);
  o.mgm_neighbours = 1, o.byte_storage = false;
  EXPECT_EQ(waiting_sum_bytes(o, census_5x5, 1), 2);
}

}  // namespace
}  // namespace diastereo::stereo
