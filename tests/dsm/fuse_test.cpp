// Fusion of per-pair DSMs by the median, and small-hole filling from the lower rim.

#include "diastereo/dsm/fuse.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

ImageF row(std::vector<float> values) {
  ImageF image(static_cast<int>(values.size()), 1);
  image.values() = std::move(values);
  return image;
}

TEST(FuseMedian, PerCellMedianOfTheFiniteValues) {
  const ImageF fused =
      fuse_median({row({1, 2, kNaN, 7}), row({5, 9, kNaN, kNaN}), row({kNaN, 4, kNaN, kNaN})});
  EXPECT_FLOAT_EQ(fused(0, 0), 3.f);  // {1, 5}
  EXPECT_FLOAT_EQ(fused(1, 0), 4.f);  // {2, 9, 4}
  EXPECT_TRUE(std::isnan(fused(2, 0)));
  EXPECT_FLOAT_EQ(fused(3, 0), 7.f);
  EXPECT_EQ(test::error_from([] {
              fuse_median({row({1}), row({1, 2})});
            }).kind(),
            ErrorKind::Usage);
}

// A terrain of 40×40 cells (a slope with a bump, so that the pairs' heights vary), seen by a
// pair with a vertical offset, noise of a few centimetres and a hole of its own.
ImageF pair_dsm(float offset, std::uint32_t seed, int hole_x) {
  ImageF dsm(40, 40);
  std::uint32_t state = seed;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      state = state * 1664525u + 1013904223u;
      const float noise = (static_cast<int>((state >> 8) % 1000) - 500) * 1e-4f;  // ±5 cm
      dsm(x, y) =
          100 + 0.5f * x + (std::abs(x - 20) + std::abs(y - 20) < 6 ? 8.f : 0.f) + offset + noise;
    }
  for (int y = 0; y < 10; ++y)
    for (int x = hole_x; x < hole_x + 10; ++x) dsm(x, y) = kNaN;
  return dsm;
}

TEST(FusePairs, RegistrationRemovesEachPairsOffsetAndPutsTheMeanBack) {
  // Offsets +2.35 and −2.37 m around the first pair (the Pléiades triplet of issue 16).
  const std::vector<ImageF> dsms = {pair_dsm(0, 1, 0), pair_dsm(2.35f, 2, 10),
                                    pair_dsm(-2.37f, 3, 20)};
  FusionOptions options;
  options.method = Fusion::Median;
  options.level = Level::Mean;  // s2p's
  const FusedDsm fused = fuse_pairs(dsms, options);
  ASSERT_EQ(fused.offsets.size(), 3u);
  EXPECT_FALSE(fused.offsets[0].registered);
  EXPECT_NEAR(fused.offsets[1].offset_m, 2.35, 0.01);
  EXPECT_NEAR(fused.offsets[2].offset_m, -2.37, 0.01);
  EXPECT_TRUE(fused.offsets[2].registered);
  EXPECT_EQ(fused.offsets[1].common_cells, 40u * 40 - 200);
  EXPECT_NEAR(fused.offset_added_m, (2.35 - 2.37) / 3, 0.01);
  ASSERT_EQ(fused.before.size(), 3u);
  EXPECT_EQ(fused.before[2].a, 1);
  EXPECT_EQ(fused.before[2].b, 2);
  EXPECT_NEAR(fused.before[2].median_m, -4.72, 0.02);
  EXPECT_NEAR(fused.before[0].median_abs_m, 2.35, 0.02);
  EXPECT_LT(fused.after[2].p90_abs_m, 0.1);
  // Where the three overlap, the fused height is the terrain plus the mean offset; in the
  // first pair's hole, the other two (registered) still give it.
  EXPECT_NEAR(fused.dsm(30, 30), 100 + 15 - 0.0067, 0.06);
  EXPECT_NEAR(fused.dsm(5, 5), 100 + 2.5 - 0.0067, 0.06);
  EXPECT_EQ(fused.pairs(5, 5), 2);
  EXPECT_EQ(fused.pairs(30, 30), 3);
  EXPECT_LT(fused.spread(30, 30), 0.11);

  options.level = Level::First;  // the first pair's level: nothing added back
  const FusedDsm first = fuse_pairs(dsms, options);
  EXPECT_EQ(first.offset_added_m, 0);
  EXPECT_NEAR(first.dsm(5, 5), 100 + 2.5, 0.06);
  EXPECT_NEAR(first.dsm(30, 30), 100 + 15, 0.06);

  options.register_heights = false;  // without it the cell is the middle pair's, 0.2 m off
  const FusedDsm raw = fuse_pairs(dsms, options);
  EXPECT_EQ(raw.offsets[1].offset_m, 0);
  EXPECT_NEAR(raw.dsm(5, 5), 100 + 2.5 - 0.01, 0.06);  // the mean of +2.35 and −2.37
  EXPECT_GT(raw.spread(30, 30), 4.6);
}

TEST(FusePairs, AverageIfCloseDropsCellsWherePairsSpreadBeyondTheThreshold) {
  ImageF a = pair_dsm(0, 1, 0), b = pair_dsm(0, 2, 0), c = pair_dsm(0, 3, 0);
  c(30, 30) += 3.5f;  // one pair wrong at one cell: spread 3.5 m > 3
  b(31, 30) += 2.5f;  // spread 2.5 m: kept, the median ignores it
  FusionOptions options;
  options.method = Fusion::AverageIfClose;
  const FusedDsm fused = fuse_pairs({a, b, c}, options);
  EXPECT_TRUE(std::isnan(fused.dsm(30, 30)));
  EXPECT_NEAR(fused.dsm(31, 30), a(31, 30), 0.11);
  EXPECT_NEAR(fused.spread(30, 30), 3.5, 0.11);
  EXPECT_EQ(fused.pairs(30, 30), 3);
  options.method = Fusion::Median;  // the median keeps it
  EXPECT_NEAR(fuse_pairs({a, b, c}, options).dsm(30, 30), a(30, 30), 0.11);
  options.close_m = 0;
  EXPECT_EQ(test::error_from([&] { fuse_pairs({a, b}, options); }).kind(), ErrorKind::Usage);
}

TEST(FusePairs, PairsWithTooFewCommonCellsStayUnregistered) {
  ImageF a(40, 40, 1, kNaN), b(40, 40, 1, 7.f);
  for (int x = 0; x < 5; ++x) a(x, 0) = 1.f;  // 5 common cells < 100
  FusionOptions options;
  options.method = Fusion::Median;
  const FusedDsm fused = fuse_pairs({a, b}, options);
  EXPECT_FALSE(fused.offsets[1].registered);
  EXPECT_EQ(fused.offsets[1].common_cells, 5u);
  EXPECT_EQ(fused.offset_added_m, 0);
  EXPECT_FLOAT_EQ(fused.dsm(10, 10), 7.f);
  EXPECT_EQ(fusion_names().parse("average_if_close"), Fusion::AverageIfClose);
  EXPECT_STREQ(to_string(Fusion::AverageIfClose), "average_if_close");
  EXPECT_EQ(test::error_from([] { fusion_names().parse("mean"); }).kind(), ErrorKind::Usage);
}

ImageF square(int size, float value) {
  return ImageF(size, size, 1, value);
}

TEST(FillHoles, FlatGroundIsFilledExactly) {
  ImageF dsm = square(8, 10);
  for (int y = 3; y < 5; ++y)
    for (int x = 2; x < 5; ++x) dsm(x, y) = kNaN;
  EXPECT_EQ(fill_small_holes(dsm, 6), 6u);
  for (float v : dsm.values()) EXPECT_NEAR(v, 10, 1e-5);
}

TEST(FillHoles, HolesAreFilledFromTheirLowerRim) {
  // Ground at 0 on the left, a 10 m building on the right, a hole across the wall.
  ImageF dsm = square(8, 0);
  for (int y = 0; y < 8; ++y)
    for (int x = 4; x < 8; ++x) dsm(x, y) = 10;
  for (int y = 3; y < 5; ++y)
    for (int x = 2; x < 6; ++x) dsm(x, y) = kNaN;
  EXPECT_EQ(fill_small_holes(dsm, 8), 8u);
  for (int y = 3; y < 5; ++y)
    for (int x = 2; x < 6; ++x) EXPECT_NEAR(dsm(x, y), 0, 1e-4) << x << "," << y;
}

// One empty cell is a gap between points: the mean of its four neighbours, not the lowest.
TEST(FillHoles, ASingleCellTakesTheMeanOfItsNeighbours) {
  ImageF dsm = square(5, 0);
  dsm(1, 2) = 1, dsm(3, 2) = 2, dsm(2, 1) = 3, dsm(2, 3) = 6;
  dsm(1, 1) = 100;  // a diagonal neighbour: not part of the mean
  dsm(2, 2) = kNaN;
  EXPECT_EQ(fill_small_holes(dsm, 1), 1u);
  EXPECT_NEAR(dsm(2, 2), 3, 1e-6);
  // Two cells are filled from the lower rim: both at the ground's 0, not between 0 and 10.
  ImageF wall = square(6, 0);
  for (int y = 0; y < 6; ++y)
    for (int x = 3; x < 6; ++x) wall(x, y) = 10;
  wall(2, 2) = kNaN, wall(3, 2) = kNaN;
  EXPECT_EQ(fill_small_holes(wall, 2), 2u);
  EXPECT_NEAR(wall(2, 2), 0, 1e-4);
  EXPECT_NEAR(wall(3, 2), 0, 1e-4);
}

TEST(FillHoles, LargeHolesAndRegionsOnTheBorderStayNaN) {
  ImageF dsm = square(10, 1);
  for (int y = 2; y < 6; ++y)
    for (int x = 2; x < 6; ++x) dsm(x, y) = kNaN;  // 16 cells
  dsm(0, 8) = kNaN;                                // touches the border
  dsm(8, 8) = kNaN;                                // a 1-cell hole
  EXPECT_EQ(fill_small_holes(dsm, 15), 1u);
  EXPECT_TRUE(std::isnan(dsm(3, 3)));
  EXPECT_TRUE(std::isnan(dsm(0, 8)));
  EXPECT_NEAR(dsm(8, 8), 1, 1e-6);
  EXPECT_EQ(fill_small_holes(dsm, 0), 0u);
  EXPECT_TRUE(std::isnan(dsm(3, 3)));
}

}  // namespace
}  // namespace diastereo::dsm
