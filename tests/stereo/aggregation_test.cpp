// aggregate_costs_by_row hands over, row by row, exactly the sums aggregate_costs keeps with
// everything in 16 bits: for every plan (SGM 4/5/8/16, MGM), thread count (which decides the
// pass groups, whether a row waits in bytes, in 16-bit sums or not at all), penalty (whether L
// is stored in bytes) and L storage, every row once and bit for bit. And aggregate_costs itself
// against SGM's recursion written out by its definition, for every SGM path set.

#include "diastereo/stereo/aggregation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "diastereo/stereo/census.hpp"
#include "synthetic_pair.hpp"

namespace diastereo::stereo {
namespace {

struct Offset2 {
  int dx, dy;  // from p to the neighbour q whose L feeds L(p)
};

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

// S by the definition of SGM, one direction at a time over the whole image: for each pixel p
// whose neighbour q = p + offset lies inside,
//   L(p, d) = C(p, d) + min(L(q, d), L(q, d ± 1) + P1, min_k L(q, k) + P2) − min_k L(q, k),
// and L(p, d) = C(p, d) where it lies outside; slots outside [0, span) do not exist. Pixels
// are visited so that q comes before p. None of the aggregation's line buffers, pass groups,
// rings or kernels: what they all must add up to.
std::vector<int> sums_by_definition(const CostVolume& c, const std::vector<Offset2>& offsets,
                                    int p1, int p2) {
  const int w = c.width, h = c.height, span = c.span;
  const auto at = [&](int x, int y) { return (static_cast<std::size_t>(y) * w + x) * span; };
  std::vector<int> sum(c.cost.size(), 0), l(c.cost.size());
  for (const Offset2& o : offsets) {
    // Rows in the order that puts q's row first; within a row, x likewise when q is on it.
    for (int j = 0; j < h; ++j) {
      const int y = o.dy > 0 ? h - 1 - j : j;
      for (int i = 0; i < w; ++i) {
        const int x = o.dy == 0 && o.dx > 0 ? w - 1 - i : i;
        const int qx = x + o.dx, qy = y + o.dy;
        const std::uint8_t* cost = c.cost.data() + at(x, y);
        int* lp = l.data() + at(x, y);
        if (qx < 0 || qy < 0 || qx >= w || qy >= h) {
          for (int d = 0; d < span; ++d) lp[d] = cost[d];
        } else {
          const int* lq = l.data() + at(qx, qy);
          const int q_min = *std::min_element(lq, lq + span);
          for (int d = 0; d < span; ++d) {
            int best = std::min(lq[d], q_min + p2);
            if (d > 0) best = std::min(best, lq[d - 1] + p1);
            if (d + 1 < span) best = std::min(best, lq[d + 1] + p1);
            lp[d] = cost[d] + best - q_min;
          }
        }
      }
    }
    for (std::size_t k = 0; k < sum.size(); ++k) sum[k] += l[k];
  }
  return sum;
}

TEST(Aggregation, SgmSumsAreThoseOfTheRecursionByItsDefinition) {
  // A range of 71 disparities: a span of 72, so that the 64- and 32-byte kernels run with a
  // tail where the CPU has them.
  test::Pair p = test::slanted_pair(97, 61, 6.3, 0.05, 5);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0, 6);
  for (ImageF* img : {&p.left, &p.right})
    for (float& v : img->values()) v += noise(rng);
  const CensusWindow window{5, 5};
  const CensusImage left = census_transform(p.left, window),
                    right = census_transform(p.right, window);
  const DisparityWindows windows = uniform_windows(97, 61, -20, 50);
  const CostVolume costs = census_cost_volume(left, right, census_bits(window), windows);
  ASSERT_EQ(costs.span, 72);
  const std::vector<Offset2> down = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
  const std::vector<Offset2> up = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}};
  const std::vector<Offset2> knights = {{-2, -1}, {2, -1}, {2, 1},  {-2, 1},
                                        {-1, -2}, {-1, 2}, {1, -2}, {1, 2}};
  std::map<int, std::vector<Offset2>> directions;
  directions[4] = {{-1, 0}, {0, -1}, {1, 0}, {0, 1}};
  directions[5] = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}, {1, 0}};
  directions[8] = down;
  directions[8].insert(directions[8].end(), up.begin(), up.end());
  directions[16] = directions[8];
  directions[16].insert(directions[16].end(), knights.begin(), knights.end());
  for (const auto& [paths, offsets] : directions)
    for (const int p2 : {32, 110}) {
      const std::vector<int> expected = sums_by_definition(costs, offsets, 8, p2);
      for (const bool bytes : {true, false})
        for (const int threads : {1, 2, 3}) {
          SCOPED_TRACE(testing::Message() << paths << " paths, P2 " << p2 << ", threads " << threads
                                          << (bytes ? ", L in bytes" : ""));
          AggregationOptions o;
          o.paths = paths, o.p1 = 8, o.p2 = p2, o.byte_storage = bytes;
          const AggregatedVolume s = aggregate_costs(costs, windows, o, {threads, nullptr});
          ASSERT_EQ(s.sum.size(), expected.size());
          std::size_t differing = 0, first = expected.size();
          for (std::size_t k = 0; k < expected.size(); ++k)
            if (s.sum[k] != expected[k]) ++differing, first = std::min(first, k);
          EXPECT_EQ(differing, 0u)
              << "first at pixel " << first / costs.span << ", slot " << first % costs.span;
        }
    }
}

// Lines shorter than the passes' reach (the knight moves look two pixels back): one and two
// pixels wide or high.
TEST(Aggregation, LinesShorterThanThePassesReachFollowTheDefinitionToo) {
  const std::vector<Offset2> sixteen = {{-1, 0},  {-1, -1}, {0, -1},  {1, -1}, {1, 0}, {1, 1},
                                        {0, 1},   {-1, 1},  {-2, -1}, {2, -1}, {2, 1}, {-2, 1},
                                        {-1, -2}, {-1, 2},  {1, -2},  {1, 2}};
  for (const auto& [w, h] : {std::pair{1, 9}, std::pair{9, 1}, std::pair{2, 5}, std::pair{5, 2}}) {
    ImageF left(w, h), right(w, h);
    std::mt19937 rng(w * 10 + h);
    std::uniform_real_distribution<float> value(0, 255);
    for (ImageF* img : {&left, &right})
      for (float& v : img->values()) v = value(rng);
    const CensusWindow window{3, 3};
    const CensusImage cl = census_transform(left, window), cr = census_transform(right, window);
    const DisparityWindows windows = uniform_windows(w, h, 0, 7);
    const CostVolume costs = census_cost_volume(cl, cr, census_bits(window), windows);
    const std::vector<int> expected = sums_by_definition(costs, sixteen, 8, 32);
    for (const int threads : {1, 2}) {
      SCOPED_TRACE(testing::Message() << w << " x " << h << ", threads " << threads);
      AggregationOptions o;
      o.paths = 16, o.p1 = 8, o.p2 = 32;
      const AggregatedVolume s = aggregate_costs(costs, windows, o, {threads, nullptr});
      ASSERT_EQ(s.sum.size(), expected.size());
      for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(s.sum[k], expected[k]) << k;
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
