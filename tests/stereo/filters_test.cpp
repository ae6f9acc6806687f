// Post-processing filters and the sub-pixel fits on hand-made values.

#include "diastereo/stereo/filters.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "diastereo/core/simd.hpp"
#include "diastereo/stereo/selection.hpp"

namespace diastereo::stereo {
namespace {

TEST(Median, IgnoresNanAndKeepsHoles) {
  ImageF d(5, 5, 1, 10.0f);
  d(2, 2) = 50;   // an outlier: replaced by the median of its 3×3
  d(0, 0) = NAN;  // a hole: stays a hole
  d(4, 4) = 30;   // corner: median of the 4 values around, two middle ones averaged
  const ImageF m = median3x3(d);
  EXPECT_FLOAT_EQ(m(2, 2), 10.0f);
  EXPECT_TRUE(std::isnan(m(0, 0)));
  EXPECT_FLOAT_EQ(m(1, 1), 10.0f);  // 8 finite values (NaN skipped) around: 10
  EXPECT_FLOAT_EQ(m(4, 4), 10.0f);
  ImageF ramp(6, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) ramp(x, y) = static_cast<float>(x);
  const ImageF r = median3x3(ramp);
  EXPECT_FLOAT_EQ(r(3, 2), 3.0f);  // a ramp is its own median
  EXPECT_FLOAT_EQ(r(0, 2), 0.5f);  // the edge: {0, 0, 0, 1, 1, 1}
}

// The median of the finite values of the 3×3 block, written the plain way.
float reference_median(const ImageF& in, int x, int y) {
  std::vector<float> v;
  for (int yy = std::max(0, y - 1); yy <= std::min(in.height() - 1, y + 1); ++yy)
    for (int xx = std::max(0, x - 1); xx <= std::min(in.width() - 1, x + 1); ++xx)
      if (std::isfinite(in(xx, yy))) v.push_back(in(xx, yy));
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5f * (v[n / 2 - 1] + v[n / 2]);
}

// Rows are done sixteen pixels a register: widths around multiples of 16, every count of
// finite neighbours (NaN and ±inf holes of every density), and every instruction set, against
// the plain median, bit for bit.
TEST(Median, EveryPixelIsThePlainMedianOfItsFiniteNeighbours) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> value(-40.0f, 40.0f), chance(0.0f, 1.0f);
  int compared = 0;
  for (const int width : {17, 18, 33, 50, 64, 71})
    for (const float holes : {0.0f, 0.2f, 0.5f, 0.85f}) {
      ImageF d(width, 7);
      for (float& v : d.values()) {
        const float c = chance(rng);
        v = c < holes ? (c < holes / 8 ? std::numeric_limits<float>::infinity() : NAN)
                      : std::round(value(rng) * 4) / 4;  // ties, so equal values are sorted too
      }
      for (const SimdLevel level : {SimdLevel::Baseline, SimdLevel::Avx2, SimdLevel::Avx512}) {
        if (level > detected_simd_level()) continue;
        set_simd_level_override(level);
        const ImageF m = median3x3(d, 2);
        for (int y = 0; y < d.height(); ++y)
          for (int x = 0; x < width; ++x) {
            SCOPED_TRACE(testing::Message() << to_string(level) << ", width " << width << ", holes "
                                            << holes << ", pixel " << x << ", " << y);
            if (!std::isfinite(d(x, y))) {
              EXPECT_TRUE(std::isnan(m(x, y)));
              continue;
            }
            const float expected = reference_median(d, x, y);
            EXPECT_EQ(std::memcmp(&expected, &m(x, y), sizeof expected), 0)
                << expected << " against " << m(x, y);
            ++compared;
          }
      }
      set_simd_level_override(std::nullopt);
    }
  EXPECT_GT(compared, 2000);
}

TEST(LeftRight, KeepsConsistentPairsAndRejectsTheRest) {
  ImageF left(10, 1, 1, 3.0f), right(10, 1, 1, 3.0f);
  left(5, 0) = 3.4f;  // right pixel round(1.6) = 2 says 3: |2 + 3 − 5| = 0
  right(4, 0) = 5.5f;
  left(7, 0) = 3.0f;  // right pixel 4 says 5.5: |4 + 5.5 − 7| = 2.5 > 1
  left(1, 0) = 3.0f;  // right pixel −2: outside
  right(6, 0) = NAN;
  left(9, 0) = 3.0f;                                  // right pixel 6 has no disparity
  EXPECT_EQ(left_right_check(left, right, 1.0), 5u);  // u = 0, 1, 2 (outside), 7 and 9
  EXPECT_FLOAT_EQ(left(5, 0), 3.4f);
  EXPECT_TRUE(std::isnan(left(7, 0)));
  EXPECT_TRUE(std::isnan(left(1, 0)));
  EXPECT_FLOAT_EQ(left(3, 0), 3.0f);
  EXPECT_TRUE(std::isnan(left(9, 0)));
  EXPECT_FLOAT_EQ(left(8, 0), 3.0f);
}

TEST(Speckles, SmallRegionsGoLargeOnesStay) {
  ImageF d(20, 10, 1, 5.0f);
  for (int y = 2; y < 4; ++y)
    for (int x = 2; x < 4; ++x) d(x, y) = 20;              // 4 px island
  for (int x = 10; x < 20; ++x) d(x, 8) = d(x, 9) = 30;    // 20 px strip
  for (int x = 0; x < 20; ++x) d(x, 6) = 5.0f + 0.5f * x;  // a ramp joined to the background
  const std::size_t removed = remove_speckles(d, 10, 1.0);
  EXPECT_EQ(removed, 4u);
  EXPECT_TRUE(std::isnan(d(2, 2)));
  EXPECT_FLOAT_EQ(d(15, 9), 30.0f);
  EXPECT_FLOAT_EQ(d(19, 6), 14.5f);
  EXPECT_EQ(remove_speckles(d, 0, 1.0), 0u);  // off
}

// The regions by the definition: a flood fill from each finite pixel over 4-neighbours at most
// `range` apart.
ImageF speckles_by_flood_fill(ImageF d, int max_size, double range) {
  const int w = d.width(), h = d.height();
  std::vector<char> seen(d.size(), 0);
  for (int start = 0; start < w * h; ++start) {
    if (seen[start] || !std::isfinite(d.data()[start])) continue;
    std::vector<int> region, stack{start};
    seen[start] = 1;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      region.push_back(p);
      const int x = p % w, y = p / w;
      for (const int q :
           {x > 0 ? p - 1 : -1, x + 1 < w ? p + 1 : -1, y > 0 ? p - w : -1, y + 1 < h ? p + w : -1})
        if (q >= 0 && !seen[q] && std::isfinite(d.data()[q]) &&
            std::abs(d.data()[p] - d.data()[q]) <= range)
          seen[q] = 1, stack.push_back(q);
    }
    if (static_cast<int>(region.size()) <= max_size)
      for (const int p : region) d.data()[p] = NAN;
  }
  return d;
}

// Random maps with holes, plateaus and ramps that cross the bands of rows each thread joins:
// the same pixels go as with the flood fill, on any thread count.
TEST(Speckles, SameRegionsAsAFloodFillOnAnyThreadCount) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> level(0, 5);
  std::uniform_real_distribution<float> chance(0.0f, 1.0f);
  int removed_somewhere = 0;
  for (const int height : {1, 15, 40, 97})
    for (const float holes : {0.0f, 0.3f, 0.6f}) {
      ImageF d(53, height);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < 53; ++x) {
          const float c = chance(rng);
          d(x, y) = c < holes ? (c < holes / 6 ? std::numeric_limits<float>::infinity() : NAN)
                              : static_cast<float>(level(rng)) + 0.01f * ((x + y) % 3);
        }
      for (const int max_size : {1, 6, 40}) {
        const ImageF expected = speckles_by_flood_fill(d, max_size, 1.0);
        for (const int threads : {1, 2, 3, 4, 7}) {
          ImageF got = d;
          const std::size_t removed = remove_speckles(got, max_size, 1.0, threads);
          std::size_t differing = 0, expected_removed = 0;
          for (std::size_t i = 0; i < d.size(); ++i) {
            const bool gone = !std::isfinite(expected.data()[i]) && std::isfinite(d.data()[i]);
            expected_removed += gone;
            differing += std::isfinite(got.data()[i]) != std::isfinite(expected.data()[i]);
          }
          EXPECT_EQ(differing, 0u) << "height " << height << ", holes " << holes << ", size "
                                   << max_size << ", threads " << threads;
          EXPECT_EQ(removed, expected_removed);
          removed_somewhere += removed > 0;
        }
      }
    }
  EXPECT_GT(removed_somewhere, 100);  // the maps do have speckles
}

// Both filters round u − d to a right column as std::lround does (halves away from zero): on
// exact halves either side of zero, their neighbours one float away, whole numbers and far
// values, the column they read is std::lround's. Odd columns have no data, so every choice
// between two neighbouring columns shows in the verdict.
TEST(LeftRight, RoundsToTheColumnLroundGives) {
  const int w = 16;
  std::vector<float> cases;
  for (int k = -3; k < w + 3; ++k)
    for (const float f : {0.0f, 0.5f, -0.5f, 0.25f, 0.75f}) {
      const float d = static_cast<float>(k) + f;
      cases.insert(cases.end(), {d, std::nextafter(d, 1e9f), std::nextafter(d, -1e9f)});
    }
  cases.insert(cases.end(), {3e9f, -3e9f, 1e30f, -1e30f});
  const int h = static_cast<int>(cases.size());
  ImageF left(w, h), right(w, h);
  ImageU8 right_valid(w, h, 1, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      left(x, y) = cases[static_cast<std::size_t>(y)] + static_cast<float>(x % 3) - 1;
      right(x, y) = x % 2 == 0 ? 0.0f : NAN;
      right_valid(x, y) = x % 2 == 0;
    }
  ImageF unmatched = left;
  const auto kept = [&](int u, float d) {
    const long xr = std::lround(static_cast<float>(u) - d);
    return xr >= 0 && xr < w && xr % 2 == 0;
  };
  std::size_t expected = 0;
  for (int y = 0; y < h; ++y)
    for (int u = 0; u < w; ++u) expected += !kept(u, left(u, y));
  const ImageF before = left;
  EXPECT_EQ(left_right_check(left, right, 1e12), expected);
  EXPECT_EQ(reject_unmatched(unmatched, right_valid), expected);
  for (int y = 0; y < h; ++y)
    for (int u = 0; u < w; ++u) {
      const bool keep = kept(u, before(u, y));
      EXPECT_EQ(std::isfinite(left(u, y)), keep) << "u " << u << ", d " << before(u, y);
      EXPECT_EQ(std::isfinite(unmatched(u, y)), keep) << "u " << u << ", d " << before(u, y);
    }
}

TEST(Unmatched, MatchesIntoNoDataAreRejected) {
  ImageF d(8, 1, 1, 2.0f);
  ImageU8 right_valid(8, 1, 1, 1);
  right_valid(3, 0) = 0;
  EXPECT_EQ(reject_unmatched(d, right_valid), 3u);  // u = 0, 1 (outside) and 5 (→ 3)
  EXPECT_TRUE(std::isnan(d(5, 0)));
  EXPECT_FLOAT_EQ(d(6, 0), 2.0f);
}

// A roof (disparity 20) on ground (10) with an occlusion hole between them on the left: the
// roof's outer ring goes, whether the ground is next to it or across the hole; the ground and
// the roof's inside stay.
TEST(ForegroundRims, TheRoofsOuterRingGoesAcrossHoles) {
  ImageF d(30, 20, 1, 10.0f);
  for (int y = 5; y < 15; ++y)
    for (int x = 12; x < 22; ++x) d(x, y) = 20.0f;
  for (int y = 5; y < 15; ++y)
    for (int x = 8; x < 12; ++x) d(x, y) = NAN;  // the hole left of the roof
  ImageF r = d;
  const std::size_t removed = reject_foreground_rims(r, 3, 100);
  // The ring of a 10 × 10 square: 36 pixels.
  EXPECT_EQ(removed, 36u);
  EXPECT_TRUE(std::isnan(r(12, 9)));  // left edge, across the 4-px hole
  EXPECT_TRUE(std::isnan(r(21, 9)));  // right edge, next to the ground
  EXPECT_TRUE(std::isnan(r(15, 5)));  // top edge
  EXPECT_FLOAT_EQ(r(13, 9), 20.0f);   // one pixel in: kept (removing is not repeated)
  EXPECT_FLOAT_EQ(r(22, 9), 10.0f);   // the ground beside the edge: the background is right
  EXPECT_FLOAT_EQ(r(7, 9), 10.0f);    // the ground across the hole
  EXPECT_TRUE(std::isnan(r(8, 9)));   // the hole stays a hole
}

TEST(ForegroundRims, JumpAndReachAreLimits) {
  ImageF d(40, 1, 1, 10.0f);
  d(20, 0) = 13.0f;  // exactly `jump` above: kept
  d(30, 0) = 13.5f;  // above: removed
  for (int x = 31; x < 36; ++x) d(x, 0) = NAN;
  d(36, 0) = 13.0f;  // across the hole from 13.5 and next to 10: at most `jump` above either
  ImageF r = d;
  EXPECT_EQ(reject_foreground_rims(r, 3, 100), 1u);
  EXPECT_FLOAT_EQ(r(20, 0), 13.0f);
  EXPECT_TRUE(std::isnan(r(30, 0)));
  EXPECT_FLOAT_EQ(r(36, 0), 13.0f);
  // A roof 7 px across a hole from the ground: seen with a reach of 6 (7 = reach + 1), not 5.
  ImageF far(20, 1, 1, NAN);
  far(2, 0) = 10.0f;
  far(9, 0) = 20.0f;
  ImageF near_only = far, unlimited = far;
  EXPECT_EQ(reject_foreground_rims(unlimited, 3, std::numeric_limits<int>::max()), 1u);
  EXPECT_EQ(reject_foreground_rims(near_only, 3, 5), 0u);
  EXPECT_EQ(reject_foreground_rims(far, 3, 6), 1u);
  EXPECT_TRUE(std::isnan(far(9, 0)));
  // jump 0 turns the filter off.
  ImageF off = d;
  EXPECT_EQ(reject_foreground_rims(off, 0, 100), 0u);
}

TEST(Subpixel, FitsAreExactOnTheirOwnShapes) {
  // A V with slope 4 and its minimum at +0.3: samples at −1, 0, +1.
  const auto v = [](double x) { return 4 * std::abs(x - 0.3); };
  EXPECT_NEAR(subpixel_offset(Subpixel::VFit, v(-1), v(0), v(1)), 0.3, 1e-12);
  const auto p = [](double x) { return 2 * (x + 0.2) * (x + 0.2); };
  EXPECT_NEAR(subpixel_offset(Subpixel::Parabola, p(-1), p(0), p(1)), -0.2, 1e-12);
  EXPECT_EQ(subpixel_offset(Subpixel::VFit, 3, 3, 3), 0.0);
  EXPECT_EQ(subpixel_offset(Subpixel::None, 5, 0, 1), 0.0);
  EXPECT_EQ(subpixel_names().parse("parabola"), Subpixel::Parabola);
  EXPECT_THROW(subpixel_names().parse("cubic"), Error);
}

}  // namespace
}  // namespace diastereo::stereo
