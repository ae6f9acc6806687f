// Every instruction-set copy of the hot loops (core/simd.hpp) writes the bytes of the SSE2 one:
// census, costs, aggregation and selection through match_sgm, on slanted, occluded and noisy
// pairs with holes, SGM and MGM, uniform and per-pixel windows, and the sub-pixel fit on either
// source. On a CPU without AVX2 only the baseline runs and the test says so.

#include "diastereo/core/simd.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "diastereo/stereo/aggregation.hpp"
#include "diastereo/stereo/census.hpp"
#include "diastereo/stereo/cost_volume.hpp"
#include "diastereo/stereo/selection.hpp"
#include "diastereo/stereo/sgm.hpp"
#include "synthetic_pair.hpp"

namespace diastereo::stereo {
namespace {

using test::Pair;

// A pair with noise and a NaN hole on each side, so that the border and no-data paths run too.
Pair noisy_pair() {
  Pair p = test::occlusion_pair(203, 91, 70, 130, 20, 70, 3.5, 17.25);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0, 4);
  for (ImageF* img : {&p.left, &p.right})
    for (int y = 0; y < img->height(); ++y)
      for (int x = 0; x < img->width(); ++x) (*img)(x, y) += noise(rng);
  for (int y = 40; y < 52; ++y)
    for (int x = 150; x < 165; ++x) p.left(x, y) = p.right(x - 30, y + 5) = NAN;
  return p;
}

class SimdLevels : public ::testing::Test {
 protected:
  void TearDown() override { set_simd_level_override(std::nullopt); }
};

TEST_F(SimdLevels, EveryLevelWritesTheBaselineBytes) {
  if (detected_simd_level() == SimdLevel::Baseline)
    GTEST_SKIP() << "this CPU has no AVX2: only the baseline copy can run here";
  const Pair slanted = test::slanted_pair(230, 80, 6.3, 0.05, 5);
  const Pair noisy = noisy_pair();
  ImageF lo(203, 91, 1, 0.0f), hi(203, 91, 1, 24.0f);
  for (int y = 0; y < 91; ++y)
    for (int x = 0; x < 203; ++x) lo(x, y) = float(x % 7), hi(x, y) = float(14 + (x + y) % 9);
  const DisparityWindows bounded = windows_from_bounds(lo, hi, 0, 24);
  struct Case {
    const Pair* pair;
    int paths;
    bool mgm, from_costs;
    const DisparityWindows* windows;  // null: uniform [0, 24]
  };
  const Case cases[] = {{&slanted, 8, false, false, nullptr}, {&slanted, 16, false, true, nullptr},
                        {&noisy, 8, false, false, nullptr},   {&noisy, 5, false, true, nullptr},
                        {&noisy, 8, true, false, nullptr},    {&noisy, 8, false, false, &bounded},
                        {&noisy, 4, true, true, &bounded}};
  int compared = 0;
  for (const Case& c : cases) {
    const DisparityWindows uniform =
        uniform_windows(c.pair->left.width(), c.pair->left.height(), 0, 24);
    SgmOptions o;
    o.paths = c.paths, o.mgm = c.mgm, o.subpixel_from_costs = c.from_costs;
    o.census = {7, 5};
    o.speckle_size = 25;  // the default 200 px would leave little of the noisy pair to compare
    const DisparityWindows& w = c.windows ? *c.windows : uniform;
    set_simd_level_override(SimdLevel::Baseline);
    const SgmResult base = match_sgm(c.pair->left, c.pair->right, w, o, {2, nullptr});
    for (const SimdLevel level : {SimdLevel::Avx2, SimdLevel::Avx512}) {
      if (level > detected_simd_level()) continue;
      set_simd_level_override(level);
      ASSERT_EQ(simd_level(), level);
      const SgmResult other = match_sgm(c.pair->left, c.pair->right, w, o, {2, nullptr});
      EXPECT_EQ(0, std::memcmp(base.disparity.data(), other.disparity.data(),
                               base.disparity.size() * sizeof(float)))
          << to_string(level) << ", " << c.paths << (c.mgm ? " mgm" : " sgm") << " paths";
      EXPECT_EQ(base.confidence.values(), other.confidence.values()) << to_string(level);
      EXPECT_GT(base.stats.valid, base.stats.pixels / 3);  // a real result, not all NaN
      ++compared;
    }
  }
  EXPECT_GE(compared, 7);
}

// The cost volume of every level (AVX-512's with the vector bit count where the CPU has it) is
// the baseline's, byte for byte: 24-, 34- and 62-bit census codes (32- and 64-bit words), widths
// whose rows end inside a register, uniform and per-pixel windows, holes on both sides.
TEST_F(SimdLevels, CostVolumesAreTheBaselinesOnEveryCensusWindow) {
  if (detected_simd_level() == SimdLevel::Baseline)
    GTEST_SKIP() << "this CPU has no AVX2: only the baseline copy can run here";
  const Pair noisy = noisy_pair();
  ImageF lo(203, 91, 1, 0.0f), hi(203, 91, 1, 0.0f);
  for (int y = 0; y < 91; ++y)
    for (int x = 0; x < 203; ++x) lo(x, y) = float(x % 7 - 3), hi(x, y) = float(9 + (x + y) % 23);
  const DisparityWindows bounded = windows_from_bounds(lo, hi, 0, 24);
  const DisparityWindows uniform = uniform_windows(203, 91, -5, 37);
  int compared = 0;
  for (const CensusWindow census : {CensusWindow{5, 5}, CensusWindow{7, 5}, CensusWindow{9, 7}})
    for (const DisparityWindows* w : {&uniform, &bounded}) {
      set_simd_level_override(SimdLevel::Baseline);
      const CensusImage bl = census_transform(noisy.left, census);
      const CensusImage br = census_transform(noisy.right, census);
      const CostVolume base = census_cost_volume(bl, br, census_bits(census), *w, {2, nullptr});
      for (const SimdLevel level : {SimdLevel::Avx2, SimdLevel::Avx512}) {
        if (level > detected_simd_level()) continue;
        set_simd_level_override(level);
        const CensusImage l = census_transform(noisy.left, census);
        const CensusImage r = census_transform(noisy.right, census);
        const CostVolume other = census_cost_volume(l, r, census_bits(census), *w, {2, nullptr});
        ASSERT_EQ(base.cost.size(), other.cost.size());
        EXPECT_EQ(0, std::memcmp(base.cost.data(), other.cost.data(), base.cost.size()))
            << to_string(level) << ", census " << census.width << "x" << census.height;
        ++compared;
      }
    }
  EXPECT_GE(compared, 6);
}

// A random cost volume: every candidate an independent cost in [0, max cost], so that every
// branch of the recursion (same slot, ±1 + P1, the jump) wins somewhere.
CostVolume random_volume(int width, int height, int span, int max_cost, unsigned seed) {
  CostVolume v;
  v.width = width, v.height = height, v.span = span, v.max_cost = max_cost;
  v.cost = VolumeBuffer<std::uint8_t>(static_cast<std::size_t>(width) * height * span);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> cost(0, max_cost);
  for (std::size_t i = 0; i < v.cost.size(); ++i) v.cost[i] = static_cast<std::uint8_t>(cost(rng));
  return v;
}

// Per-pixel windows within [0, window − 1] whose starts and ends move from pixel to pixel, so
// that neighbours' vectors are re-aligned and the spans differ.
DisparityWindows staggered_windows(int w, int h, int window) {
  ImageF lo(w, h, 1, 0.0f), hi(w, h, 1, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      lo(x, y) = float(x % 5 - y % 3),
            hi(x, y) = std::max(lo(x, y), float(window - 1 - (x + 2 * y) % 7));
  return windows_from_bounds(lo, hi, 0, window - 1);
}

// The wide kernels run 64 or 32 slots a register and hand the rest to the 16- and 8-slot ones:
// spans below, at and between those widths, uniform and per-pixel windows, byte and 16-bit line
// totals (P2 = 32: a group of four passes sums to at most 224; P2 = 60: to 336), SGM 4, 5 and 8
// on one and two threads: sums and pass argmins equal to the baseline's, bit for bit.
TEST_F(SimdLevels, WideKernelsWriteTheBaselineSumsOnEverySpan) {
  if (detected_simd_level() == SimdLevel::Baseline)
    GTEST_SKIP() << "this CPU has no AVX2: only the baseline copy can run here";
  const int w = 37, h = 13, bits = 24;
  int compared = 0;
  for (const int window : {8, 17, 32, 45, 64, 72, 100, 136, 192, 201}) {
    const DisparityWindows uniform = uniform_windows(w, h, -3, window - 4);
    const DisparityWindows bounded = staggered_windows(w, h, window);
    for (const DisparityWindows* windows : {&uniform, &bounded}) {
      const CostVolume costs = random_volume(w, h, windows->span, bits, 11u + window);
      for (const int paths : {4, 5, 8})
        for (const int p2 : {32, 60})
          for (const int threads : {1, 2}) {
            AggregationOptions o;
            o.paths = paths, o.p2 = p2;
            set_simd_level_override(SimdLevel::Baseline);
            const AggregatedVolume base = aggregate_costs(costs, *windows, o, {threads, nullptr});
            for (const SimdLevel level : {SimdLevel::Avx2, SimdLevel::Avx512}) {
              if (level > detected_simd_level()) continue;
              set_simd_level_override(level);
              const AggregatedVolume other =
                  aggregate_costs(costs, *windows, o, {threads, nullptr});
              SCOPED_TRACE(testing::Message()
                           << to_string(level) << ", span " << windows->span << ", paths " << paths
                           << ", P2 " << p2 << ", threads " << threads
                           << (windows == &bounded ? ", per-pixel windows" : ""));
              ASSERT_EQ(base.sum.size(), other.sum.size());
              EXPECT_EQ(0, std::memcmp(base.sum.data(), other.sum.data(),
                                       base.sum.size() * sizeof(std::int16_t)));
              EXPECT_EQ(0, std::memcmp(base.pass_best.data(), other.pass_best.data(),
                                       base.pass_best.size() * sizeof(std::uint16_t)));
              ++compared;
            }
          }
    }
  }
  EXPECT_GE(compared, 240);
}

// The selection's wide kernels (the lowest score and the runner-up in masked blocks, the right
// view's offers in blocks aligned in memory, whole or masked) against the baseline, on the
// rows of real sums of random volumes: spans below, at and across the 32-lane blocks, uniform
// and per-pixel windows, pixels without data on both sides, with and without the uniqueness
// test and the fit on the costs. Left, right and check maps, confidence and the count of
// ambiguous pixels, bit for bit.
TEST_F(SimdLevels, SelectionIsTheBaselinesOnEverySpan) {
  if (detected_simd_level() == SimdLevel::Baseline)
    GTEST_SKIP() << "this CPU has no AVX2: only the baseline copy can run here";
  const int w = 71, h = 9, bits = 24;
  ImageU8 left_valid(w, h, 1, 1), right_valid(w, h, 1, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      left_valid(x, y) = (x * 7 + y * 3) % 11 != 0, right_valid(x, y) = (x * 5 + y) % 13 != 0;
  int compared = 0;
  for (const int window : {8, 17, 31, 32, 33, 45, 64, 72, 100, 201}) {
    const DisparityWindows uniform = uniform_windows(w, h, -3, window - 4);
    const DisparityWindows bounded = staggered_windows(w, h, window);
    for (const DisparityWindows* windows : {&uniform, &bounded}) {
      const CostVolume costs = random_volume(w, h, windows->span, bits, 23u + window);
      set_simd_level_override(SimdLevel::Baseline);
      const AggregatedVolume volume = aggregate_costs(costs, *windows, AggregationOptions{});
      const auto select = [&](const SelectionOptions& o) {
        RowSelection selection(costs, *windows, left_valid, right_valid, o, 1);
        std::vector<std::int16_t> row(static_cast<std::size_t>(w) * windows->span);
        for (int y = 0; y < h; ++y) {
          std::copy_n(volume.at(0, y), row.size(), row.begin());  // select_row writes to it
          selection.select_row({y, row.data(), &volume, 0});
        }
        return selection.take();
      };
      for (const double uniqueness : {1.0, 0.95})
        for (const bool on_costs : {false, true}) {
          SelectionOptions o;
          o.uniqueness = uniqueness, o.subpixel_on_costs = on_costs, o.overcount_fix = false;
          set_simd_level_override(SimdLevel::Baseline);
          const Selection base = select(o);
          for (const SimdLevel level : {SimdLevel::Avx2, SimdLevel::Avx512}) {
            if (level > detected_simd_level()) continue;
            set_simd_level_override(level);
            const Selection other = select(o);
            SCOPED_TRACE(testing::Message()
                         << to_string(level) << ", span " << windows->span << ", uniqueness "
                         << uniqueness << (on_costs ? ", fit on the costs" : "")
                         << (windows == &bounded ? ", per-pixel windows" : ""));
            const auto same = [](const ImageF& a, const ImageF& b) {
              return a.size() == b.size() &&
                     std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
            };
            EXPECT_TRUE(same(base.left, other.left));
            EXPECT_TRUE(same(base.right, other.right));
            EXPECT_TRUE(same(base.left_for_check, other.left_for_check));
            EXPECT_EQ(base.confidence.values(), other.confidence.values());
            EXPECT_EQ(base.not_unique, other.not_unique);
            ++compared;
          }
        }
    }
  }
  EXPECT_GE(compared, 80);
}

TEST(Simd, NamesAndCaps) {
  EXPECT_EQ(parse_simd_level("avx2"), SimdLevel::Avx2);
  EXPECT_EQ(parse_simd_level("sse2"), SimdLevel::Baseline);
  EXPECT_STREQ(to_string(SimdLevel::Avx512), "avx512");
  EXPECT_THROW(parse_simd_level("neon"), Error);
  set_simd_level_override(SimdLevel::Baseline);
  EXPECT_EQ(simd_level(), SimdLevel::Baseline);
  set_simd_level_override(SimdLevel::Avx512);  // never above what the CPU has
  EXPECT_LE(simd_level(), detected_simd_level());
  set_simd_level_override(std::nullopt);
}

}  // namespace
}  // namespace diastereo::stereo
