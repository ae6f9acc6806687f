// Per-cell aggregation on hand-made points: exact rasters for max, mean, median and min, the
// cell of points on cell edges, points outside, splatting radius and Gaussian weights.

#include "diastereo/dsm/accumulate.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>

#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// 3 × 2 cells of 1 m; x in [0, 3), y in (0, 2].
Grid small_grid() {
  Grid grid;
  grid.x_min = 0, grid.y_max = 2, grid.dx = grid.dy = 1, grid.width = 3, grid.height = 2;
  grid.epsg = 32631;
  return grid;
}

// cell (0,0): 1, 3, 8; cell (1,0): 5 (on its top-left corner); cell (2,1): 2, 4; and points
// that must not count: outside on the right, left and bottom edges, and non-finite.
std::vector<double> hand_made_points() {
  const double nan = std::nan("");
  return {0.25, 1.75, 1,   0.9, 1.1,   3, 0.5, 1.5, 8,   1.0, 2.0, 5,   2.5, 0.5, 2,   2.1, 0.9,
          4,    3.0,  0.5, 100, -0.01, 1, 100, 1.0, 0.0, 100, nan, 1.0, 1.0, 100, 1.5, 1.5};
}

ImageF aggregate(Aggregation aggregation, std::size_t* reached = nullptr) {
  Accumulator accumulator(small_grid(), {aggregation, 0, INFINITY});
  const std::size_t n = accumulator.add(hand_made_points());
  if (reached) *reached = n;
  return accumulator.finish();
}

void expect_raster(const ImageF& actual, const std::vector<float>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (std::isnan(expected[i]))
      EXPECT_TRUE(std::isnan(actual.values()[i])) << "cell " << i << " = " << actual.values()[i];
    else
      EXPECT_FLOAT_EQ(actual.values()[i], expected[i]) << "cell " << i;
  }
}

TEST(Accumulate, MaxMeanMedianMinOnHandMadePoints) {
  std::size_t reached = 0;
  expect_raster(aggregate(Aggregation::Max, &reached), {8, 5, kNaN, kNaN, kNaN, 4});
  EXPECT_EQ(reached, 6u);
  expect_raster(aggregate(Aggregation::Mean), {4, 5, kNaN, kNaN, kNaN, 3});
  expect_raster(aggregate(Aggregation::Median), {3, 5, kNaN, kNaN, kNaN, 3});
  expect_raster(aggregate(Aggregation::Min), {1, 5, kNaN, kNaN, kNaN, 2});
}

TEST(Accumulate, CountsArePointsPerCell) {
  Accumulator accumulator(small_grid(), {Aggregation::Max, 0, INFINITY});
  accumulator.add(hand_made_points());
  accumulator.finish();
  EXPECT_EQ(accumulator.counts().values(), (std::vector<std::uint32_t>{3, 1, 0, 0, 0, 2}));
}

TEST(Accumulate, ChunksGiveTheSameRasterAsOneCall) {
  const std::vector<double> points = hand_made_points();
  for (Aggregation a : {Aggregation::Max, Aggregation::Mean, Aggregation::Median}) {
    Accumulator accumulator(small_grid(), {a, 0, INFINITY});
    for (std::size_t i = 0; i + 3 <= points.size(); i += 3) accumulator.add(points.data() + i, 1);
    const ImageF chunked = accumulator.finish();
    const ImageF whole = aggregate(a);
    for (std::size_t i = 0; i < whole.size(); ++i)
      EXPECT_TRUE(chunked.values()[i] == whole.values()[i] ||
                  (std::isnan(chunked.values()[i]) && std::isnan(whole.values()[i])));
  }
}

// Rows are split between threads: the same bits whatever the thread count (and each point
// counted once in the returned total, even when it reaches several bands).
TEST(Accumulate, ResultDoesNotDependOnTheThreadCount) {
  Grid grid = small_grid();
  grid.width = 40, grid.height = 37;
  std::vector<double> points;
  std::uint64_t state = 12345;
  auto next = [&] {
    return (state = state * 6364136223846793005ULL + 1442695040888963407ULL) >> 11;
  };
  for (int i = 0; i < 20000; ++i)
    points.insert(points.end(),
                  {next() % 4200 / 100.0 - 1, 2 - next() % 3900 / 100.0, next() % 100000 / 997.0});
  for (Aggregation a : {Aggregation::Max, Aggregation::Mean, Aggregation::Median}) {
    std::vector<ImageF> results;
    std::vector<std::size_t> reached;
    for (int threads : {1, 2, 3, 7}) {
      omp_set_num_threads(threads);
      Accumulator accumulator(grid, {a, 1, 0.7});
      reached.push_back(accumulator.add(points));
      results.push_back(accumulator.finish());
    }
    omp_set_num_threads(omp_get_num_procs());
    for (std::size_t k = 1; k < results.size(); ++k) {
      EXPECT_EQ(reached[k], reached[0]);
      EXPECT_EQ(0, std::memcmp(results[k].data(), results[0].data(), results[0].size() * 4))
          << to_string(a);
    }
  }
}

TEST(Accumulate, EvenMedianIsTheMeanOfTheMiddleValues) {
  Accumulator accumulator(small_grid(), {Aggregation::Median, 0, INFINITY});
  accumulator.add({0.5, 1.5, 7, 0.5, 1.5, 1, 0.5, 1.5, 2, 0.5, 1.5, 100});
  EXPECT_FLOAT_EQ(accumulator.finish()(0, 0), 4.5f);
}

TEST(Accumulate, RadiusSpreadsAPointToTheCellsAround) {
  Grid grid = small_grid();
  grid.height = 3, grid.y_max = 3;
  Accumulator accumulator(grid, {Aggregation::Max, 1, INFINITY});
  EXPECT_EQ(accumulator.add({1.5, 1.5, 7}), 1u);
  const ImageF dsm = accumulator.finish();
  for (float v : dsm.values()) EXPECT_EQ(v, 7.f);
  // A point just left of the grid still reaches the cells of column 0 within the radius.
  Accumulator edge(grid, {Aggregation::Max, 1, INFINITY});
  EXPECT_EQ(edge.add({-0.5, 2.5, 3}), 1u);
  EXPECT_EQ(edge.add({-1.5, 2.5, 3}), 0u);
  edge.finish();
  EXPECT_EQ(edge.counts().values(), (std::vector<std::uint32_t>{1, 0, 0, 1, 0, 0, 0, 0, 0}));
}

TEST(Accumulate, GaussianWeightsOfTheMeanUseTheDistanceToTheCellCentre) {
  const double sigma = 1.0;
  Accumulator accumulator(small_grid(), {Aggregation::Mean, 1, sigma});
  accumulator.add({0.5, 1.5, 10, 1.5, 1.5, 20});  // centres of cells (0,0) and (1,0)
  const ImageF dsm = accumulator.finish();
  const double w1 = std::exp(-1.0 / (2 * sigma * sigma));  // 1 m away
  const double w2 = std::exp(-2.0 / (2 * sigma * sigma));  // √2 m away
  EXPECT_NEAR(dsm(0, 0), (10 + 20 * w1) / (1 + w1), 1e-5);
  EXPECT_NEAR(dsm(1, 0), (10 * w1 + 20) / (1 + w1), 1e-5);
  EXPECT_NEAR(dsm(2, 0), 20, 1e-5);  // only the second point reaches it
  EXPECT_NEAR(dsm(0, 1), (10 * w1 + 20 * w2) / (w1 + w2), 1e-5);

  Accumulator equal(small_grid(), {Aggregation::Mean, 1, INFINITY});
  equal.add({0.5, 1.5, 10, 1.5, 1.5, 20});
  EXPECT_FLOAT_EQ(equal.finish()(0, 0), 15.f);
}

TEST(Accumulate, BadOptionsAreUsageErrors) {
  EXPECT_EQ(test::error_from([] {
              check_options({Aggregation::Max, -1, INFINITY});
            }).kind(),
            ErrorKind::Usage);
  EXPECT_EQ(test::error_from([] {
              check_options({Aggregation::Mean, 0, 0.0});
            }).kind(),
            ErrorKind::Usage);
  EXPECT_EQ(test::error_from([] { aggregation_names().parse("average"); }).kind(),
            ErrorKind::Usage);
  EXPECT_EQ(aggregation_names().parse("median"), Aggregation::Median);
}

}  // namespace
}  // namespace diastereo::dsm
