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
