// The census transform and its Hamming cost volume on hand-made images.

#include "diastereo/stereo/census.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/stereo/cost_volume.hpp"
#include "support/test_support.hpp"

namespace diastereo::stereo {
namespace {

TEST(Census, BitsSayWhichNeighboursAreBrighter) {
  // 3×3 window, neighbours in row-major order without the centre: bit 0 is (−1, −1).
  ImageF img(3, 3, 1, 5.0f);
  img(0, 0) = 9;  // brighter: bit 0
  img(2, 2) = 7;  // brighter: bit 7
  img(1, 0) = 1;  // darker: 0
  const CensusImage c = census_transform(img, {3, 3});
  EXPECT_EQ(c.codes(1, 1), 0b10000001u);
  EXPECT_EQ(census_bits({3, 3}), 8);
  EXPECT_EQ(census_bits({9, 7}), 62);
}

TEST(Census, OutsideAndNanNeighboursCompareAsNotBrighter) {
  ImageF img(3, 3, 1, 5.0f);
  img(0, 1) = NAN;
  img(2, 1) = 8;  // bit 4
  const CensusImage c = census_transform(img, {3, 3});
  EXPECT_EQ(c.codes(1, 1), 1u << 4);
  EXPECT_EQ(c.valid(0, 1), 0);
  EXPECT_EQ(c.valid(1, 1), 1);
  // The corner pixel has five neighbours outside: only (1, 0), (0, 1), (1, 1) can set bits,
  // and the NaN centre of (0, 1) is never darker than anything.
  EXPECT_EQ(c.codes(0, 1), 0u);
}

TEST(Census, UnsupportedWindowsAreUsageErrors) {
  for (const CensusWindow w : {CensusWindow{4, 5}, CensusWindow{5, 4}, CensusWindow{1, 1},
                               CensusWindow{11, 7}, CensusWindow{9, 9}})
    EXPECT_EQ(diastereo::test::error_from([&] { check_census_window(w); }).kind(), ErrorKind::Usage)
        << w.width << "x" << w.height;
  EXPECT_NO_THROW(check_census_window({9, 7}));
}

TEST(CostVolume, HammingDistancesInOurSign) {
  // Right = left moved 2 px left: left (u, v) matches right (u − 2, v).
  ImageF left(16, 5), right(16, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 16; ++x) {
      left(x, y) = static_cast<float>((x * 7 + y * 13) % 11);
      right(x, y) = static_cast<float>(((x + 2) * 7 + y * 13) % 11);
    }
  const CensusImage cl = census_transform(left, {5, 5}), cr = census_transform(right, {5, 5});
  const DisparityWindows win = uniform_windows(16, 5, 0, 4);
  const CostVolume v = census_cost_volume(cl, cr, 24, win);
  EXPECT_EQ(v.span, 8);
  for (int x = 4; x < 12; ++x) EXPECT_EQ(v.at(x, 2)[2], 0) << x;  // slot 2 = disparity 2
  EXPECT_GT(v.at(8, 2)[1], 0);
  // Candidates outside the right image, and slots past the window, cost the maximum.
  EXPECT_EQ(v.at(1, 2)[3], 24);
  EXPECT_EQ(v.at(8, 2)[5], 24);
  EXPECT_EQ(v.at(8, 2)[7], 24);
}

TEST(CostVolume, NoDataPixelsKeepTwoFreeSlots) {
  // s2p shrinks a NaN pixel's range to [dm, dm + 1]: cost 0 there, the maximum elsewhere.
  ImageF left(12, 5, 1, 1.0f), right(12, 5, 1, 1.0f);
  left(6, 2) = NAN;
  right(3, 2) = NAN;
  const CensusImage cl = census_transform(left, {3, 3}), cr = census_transform(right, {3, 3});
  const CostVolume v = census_cost_volume(cl, cr, 8, uniform_windows(12, 5, 0, 7));
  EXPECT_EQ(v.at(6, 2)[0], 0);
  EXPECT_EQ(v.at(6, 2)[1], 0);
  EXPECT_EQ(v.at(6, 2)[2], 8);
  // Left (9, 2) at disparity 6 looks at the NaN right pixel (3, 2): impossible.
  EXPECT_EQ(v.at(9, 2)[6], 8);
  EXPECT_EQ(v.at(9, 2)[5], 0);
}

TEST(DisparityWindows, BoundsRastersMustAgree) {
  ImageF lo(4, 4, 1, 2.0f), hi(4, 4, 1, 5.0f);
  hi(1, 1) = 1;
  EXPECT_EQ(diastereo::test::error_from([&] { windows_from_bounds(lo, hi, 0, 10); }).kind(),
            ErrorKind::Input);
  EXPECT_EQ(
      diastereo::test::error_from([&] { windows_from_bounds(lo, ImageF(3, 4), 0, 10); }).kind(),
      ErrorKind::Input);
  EXPECT_EQ(diastereo::test::error_from([] { uniform_windows(4, 4, 5, 2); }).kind(),
            ErrorKind::Usage);
  hi(1, 1) = 5.5;
  const DisparityWindows w = windows_from_bounds(lo, hi, 0, 10);
  EXPECT_EQ(w.hi[w.index(1, 1)], 6);  // ceil
  EXPECT_EQ(w.span, 8);               // 5 slots, rounded up
  EXPECT_EQ(w.d_min, 2);
  EXPECT_EQ(w.d_max, 6);
}

}  // namespace
}  // namespace diastereo::stereo
