// The census SGM / MGM matcher on small synthetic pairs whose disparity is known exactly.

#include "diastereo/stereo/sgm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>

#include "stereo/synthetic_pair.hpp"
#include "support/test_support.hpp"

namespace diastereo::stereo {
namespace {

using test::Pair;

// No post-processing: what the aggregation and WTA alone give. A sub-pixel fit, when a test
// turns it on, reads the census costs unless the test says otherwise.
SgmOptions raw_options() {
  SgmOptions o;
  o.subpixel = Subpixel::None;
  o.subpixel_from_costs = true;
  o.uniqueness = 1;
  o.left_right = false;
  o.median = false;
  o.speckle_size = 0;
  return o;
}

struct Errors {
  int compared = 0, valid = 0, exact = 0;
  double mean_abs = 0;
};

// Compares pixels whose match lies inside the right image and `margin` px from every border
// (census windows and paths starting there see less).
Errors compare(const ImageF& disparity, const ImageF& truth, int margin = 4) {
  Errors e;
  for (int y = margin; y < truth.height() - margin; ++y)
    for (int x = margin; x < truth.width() - margin; ++x) {
      const float t = truth(x, y);
      if (!std::isfinite(t) || x - t < margin) continue;
      ++e.compared;
      const float d = disparity(x, y);
      if (!std::isfinite(d)) continue;
      ++e.valid;
      e.exact += d == t;
      e.mean_abs += std::abs(d - t);
    }
  if (e.valid) e.mean_abs /= e.valid;
  return e;
}

struct PathCase {
  int paths;
  bool mgm;
};

class EveryPathSet : public ::testing::TestWithParam<PathCase> {};

TEST_P(EveryPathSet, ConstantIntegerShiftIsFoundExactly) {
  const Pair p = test::slanted_pair(96, 64, 7, 0);
  SgmOptions o = raw_options();
  o.paths = GetParam().paths;
  o.mgm = GetParam().mgm;
  const SgmResult r = match_sgm(p.left, p.right, uniform_windows(96, 64, 0, 20), o);
  const Errors e = compare(r.disparity, p.truth);
  EXPECT_EQ(e.valid, e.compared);
  EXPECT_EQ(e.exact, e.compared) << "mean error " << e.mean_abs;
  // On a clean shift every pass finds the same minimum.
  int unanimous = 0;
  for (int y = 10; y < 54; ++y)
    for (int x = 30; x < 86; ++x) unanimous += r.confidence(x, y) == o.paths;
  EXPECT_GT(unanimous, 0.95 * 44 * 56);
}

INSTANTIATE_TEST_SUITE_P(Sgm, EveryPathSet,
                         ::testing::Values(PathCase{4, false}, PathCase{5, false},
                                           PathCase{8, false}, PathCase{16, false},
                                           PathCase{4, true}, PathCase{8, true}),
                         [](const auto& info) {
                           return (info.param.mgm ? "Mgm" : "Sgm") +
                                  std::to_string(info.param.paths);
                         });

TEST(Sgm, SubpixelRefinementOnASlantedSurface) {
  // d = 3 + 0.06 u: 3 … 10.6 px across the image, every fraction of a pixel occurs.
  const Pair p = test::slanted_pair(128, 64, 3, 0.06);
  const DisparityWindows win = uniform_windows(128, 64, 0, 16);
  SgmOptions o = raw_options();
  const Errors integer = compare(match_sgm(p.left, p.right, win, o).disparity, p.truth);
  o.subpixel = Subpixel::VFit;
  const Errors vfit = compare(match_sgm(p.left, p.right, win, o).disparity, p.truth);
  o.subpixel = Subpixel::Parabola;
  const Errors parabola = compare(match_sgm(p.left, p.right, win, o).disparity, p.truth);
  o.subpixel = Subpixel::VFit;
  o.subpixel_from_costs = false;
  const Errors on_sums = compare(match_sgm(p.left, p.right, win, o).disparity, p.truth);
  std::printf(
      "[ slanted    ] mean |error|: integer %.3f, vfit %.3f, parabola %.3f, vfit on S "
      "%.3f px\n",
      integer.mean_abs, vfit.mean_abs, parabola.mean_abs, on_sums.mean_abs);
  EXPECT_NEAR(integer.mean_abs, 0.25, 0.05);  // rounding a uniform fraction: 1/4 px
  EXPECT_EQ(vfit.valid, vfit.compared);
  EXPECT_LT(vfit.mean_abs, 0.1);      // measured 0.069
  EXPECT_LT(parabola.mean_abs, 0.1);  // measured 0.084
  EXPECT_LT(on_sums.mean_abs, 0.15);  // measured 0.105: the locking of the next test
}

// Mean signed error over the compared pixels.
double bias(const ImageF& disparity, const ImageF& truth) {
  double sum = 0;
  int n = 0;
  for (int y = 4; y < truth.height() - 4; ++y)
    for (int x = 24; x < truth.width() - 4; ++x) sum += disparity(x, y) - truth(x, y), ++n;
  return sum / n;
}

TEST(Sgm, SubpixelRefinementIsNotLockedToWholePixels) {
  // A constant shift of 5.25 px: the fit on the census costs finds the fraction; the fit on
  // the aggregated S (the default, s2p's and OpenCV's way) gives 5.10 —
  // every pass agrees on 5, so S(4) and S(6) are both raised by the same P1 terms.
  const DisparityWindows win = uniform_windows(128, 64, 0, 16);
  for (const double fraction : {0.25, 0.5, 0.75}) {
    const Pair p = test::slanted_pair(128, 64, 5 + fraction, 0, 7);
    SgmOptions o = raw_options();
    o.subpixel = Subpixel::VFit;
    const double from_costs = bias(match_sgm(p.left, p.right, win, o).disparity, p.truth);
    o.subpixel_from_costs = false;
    const double from_sums = bias(match_sgm(p.left, p.right, win, o).disparity, p.truth);
    std::printf("[ constant   ] %.2f px: bias %+.3f from the costs, %+.3f from S\n", 5 + fraction,
                from_costs, from_sums);
    EXPECT_LT(std::abs(from_costs), 0.05) << fraction;
    EXPECT_LE(std::abs(from_costs), std::abs(from_sums) + 0.01) << fraction;
  }
}

TEST(Sgm, BitIdenticalWhateverTheThreadCount) {
  const Pair p = test::occlusion_pair(160, 96, 60, 110, 20, 70, 4, 16);
  ImageF bounds_min(160, 96, 1, 0.0f), bounds_max(160, 96, 1, 24.0f);
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 160; ++x)
      if (std::isfinite(p.truth(x, y)))
        bounds_min(x, y) = static_cast<float>(p.truth(x, y) - 3),
                      bounds_max(x, y) = static_cast<float>(p.truth(x, y) + 3);
  const DisparityWindows uniform = uniform_windows(160, 96, 0, 24);
  const DisparityWindows bounded = windows_from_bounds(bounds_min, bounds_max, 0, 24);
  struct Case {
    int paths;
    bool mgm;
    const DisparityWindows* windows;
  };
  for (const Case c :
       {Case{8, false, &uniform}, Case{16, false, &uniform}, Case{5, false, &uniform},
        Case{8, true, &uniform}, Case{8, false, &bounded}, Case{8, true, &bounded}}) {
    SgmOptions o;
    o.paths = c.paths;
    o.mgm = c.mgm;
    const SgmResult one = match_sgm(p.left, p.right, *c.windows, o, {1, nullptr});
    for (const int threads : {2, 3, 7}) {
      const SgmResult many = match_sgm(p.left, p.right, *c.windows, o, {threads, nullptr});
      EXPECT_EQ(0, std::memcmp(one.disparity.data(), many.disparity.data(),
                               one.disparity.size() * sizeof(float)))
          << c.paths << (c.mgm ? " mgm" : "") << ", " << threads << " threads";
      EXPECT_EQ(one.confidence.values(), many.confidence.values());
    }
  }
}

// Without the confidence the passes' argmins are not searched: the disparity must not change
// by a bit, on every path set, MGM, per-pixel windows and both thread counts, and the memory
// estimate drops by the 2 bytes per pixel and pass.
TEST(Sgm, TheDisparityIsTheSameWithoutTheConfidence) {
  const Pair p = test::occlusion_pair(160, 96, 60, 110, 20, 70, 4, 16);
  ImageF bounds_min(160, 96, 1, 2.0f), bounds_max(160, 96, 1, 20.0f);
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 40; ++x) bounds_min(x, y) = 6, bounds_max(x, y) = 12;
  const DisparityWindows uniform = uniform_windows(160, 96, 0, 24);
  const DisparityWindows bounded = windows_from_bounds(bounds_min, bounds_max, 0, 24);
  for (const DisparityWindows* windows : {&uniform, &bounded})
    for (const int paths : {4, 5, 8, 16})
      for (const bool mgm : {false, true}) {
        if (mgm && (paths == 5 || paths == 16)) continue;
        for (const int threads : {1, 2}) {
          SgmOptions o;
          o.paths = paths;
          o.mgm = mgm;
          const SgmResult with = match_sgm(p.left, p.right, *windows, o, {threads, nullptr});
          o.confidence = false;
          const SgmResult without = match_sgm(p.left, p.right, *windows, o, {threads, nullptr});
          const std::string what = std::to_string(paths) + (mgm ? " mgm" : "") + ", " +
                                   std::to_string(threads) + " threads" +
                                   (windows == &bounded ? ", bounds" : "");
          ASSERT_EQ(with.disparity.size(), without.disparity.size()) << what;
          EXPECT_EQ(0, std::memcmp(with.disparity.data(), without.disparity.data(),
                                   with.disparity.size() * sizeof(float)))
              << what;
          EXPECT_EQ(with.stats.left_right_rejected, without.stats.left_right_rejected) << what;
          EXPECT_EQ(with.confidence.size(), with.disparity.size()) << what;
          EXPECT_TRUE(without.confidence.empty()) << what;
        }
      }
  SgmOptions o;
  const MemoryEstimate with = estimate_memory(160, 96, 25, o, 2);
  o.confidence = false;
  const MemoryEstimate without = estimate_memory(160, 96, 25, o, 2);
  EXPECT_EQ(with.total() - without.total(), 2u * 160 * 96 * 8);
}

TEST(Sgm, PerPixelBoundsSearchOnlyTheirWindow) {
  // Bounds 3 px around the truth: 8 slots per pixel instead of 32, and the same answer.
  const Pair p = test::slanted_pair(128, 64, 4, 0.1);  // d = 4 … 16.7
  ImageF lo(128, 64), hi(128, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 128; ++x)
      lo(x, y) = static_cast<float>(p.truth(x, y) - 3),
            hi(x, y) = static_cast<float>(p.truth(x, y) + 3);
  const DisparityWindows bounded = windows_from_bounds(lo, hi, 0, 24);
  EXPECT_FALSE(bounded.uniform);
  EXPECT_EQ(bounded.span, 8);
  const DisparityWindows wide = uniform_windows(128, 64, 0, 24);
  EXPECT_EQ(wide.span, 32);
  SgmOptions o = raw_options();
  o.subpixel = Subpixel::VFit;
  const Errors narrow = compare(match_sgm(p.left, p.right, bounded, o).disparity, p.truth);
  const Errors full = compare(match_sgm(p.left, p.right, wide, o).disparity, p.truth);
  EXPECT_EQ(narrow.valid, narrow.compared);
  EXPECT_LT(narrow.mean_abs, 0.1);
  EXPECT_NEAR(narrow.mean_abs, full.mean_abs, 0.02);
  // The memory follows the slots.
  EXPECT_LT(estimate_memory(128, 64, bounded.span, o, 1).total(),
            estimate_memory(128, 64, wide.span, o, 1).total());
  // A pixel whose bounds exclude the truth cannot find it; NaN bounds mean the fallback range.
  lo(64, 32) = hi(64, 32) = 1;
  lo(5, 5) = NAN;
  const DisparityWindows forced_windows = windows_from_bounds(lo, hi, 0, 24);
  EXPECT_EQ(forced_windows.lo[forced_windows.index(5, 5)], 0);
  EXPECT_EQ(forced_windows.hi[forced_windows.index(5, 5)], 24);
  EXPECT_EQ(forced_windows.span, 32);
  const SgmResult forced = match_sgm(p.left, p.right, forced_windows, o);
  EXPECT_GE(forced.disparity(64, 32), 0.5f);
  EXPECT_LE(forced.disparity(64, 32), 1.5f);
}

TEST(Sgm, NoDataIsNeverMatched) {
  Pair p = test::slanted_pair(96, 64, 6, 0);
  for (int y = 20; y < 40; ++y)
    for (int x = 40; x < 60; ++x) p.left(x, y) = NAN;  // no data on the left
  for (int y = 44; y < 60; ++y)
    for (int x = 30; x < 50; ++x) p.right(x, y) = NAN;  // no data on the right: left x 36 … 55
  const SgmResult r = match_sgm(p.left, p.right, uniform_windows(96, 64, 0, 16), SgmOptions{});
  for (int y = 20; y < 40; ++y)
    for (int x = 40; x < 60; ++x) {
      EXPECT_TRUE(std::isnan(r.disparity(x, y))) << x << "," << y;
      EXPECT_EQ(r.confidence(x, y), 255);
    }
  for (int y = 44; y < 60; ++y)
    for (int x = 0; x < 96; ++x) {
      const float d = r.disparity(x, y);
      if (std::isfinite(d)) {
        const long xr = std::lround(x - d);
        EXPECT_TRUE(xr < 30 || xr >= 50) << x << "," << y << " matched into no data";
      }
    }
  // Away from the holes the pair still matches (sub-pixel noise of the census costs only).
  EXPECT_NEAR(r.disparity(80, 10), 6.0f, 0.1);
  EXPECT_NEAR(r.disparity(80, 50), 6.0f, 0.1);
}

TEST(Sgm, MemoryIsComputedFirstAndRefusedAboveTheLimit) {
  SgmOptions o;
  const MemoryEstimate m = estimate_memory(1000, 1000, 256, o, 4);
  EXPECT_EQ(m.cost_volume, 256'000'000u);
  EXPECT_EQ(m.aggregate, 512'000'000u);
  EXPECT_EQ(m.pass_minima, 16'000'000u);
  // Four pass groups on four threads: three wait for the last in 16-bit sums. On two threads
  // the two groups' rows wait in bytes, on one thread with 5 paths they do not wait at all.
  EXPECT_EQ(estimate_memory(1000, 1000, 256, o, 2).aggregate, 256'000'000u);
  SgmOptions five = o;
  five.paths = 5;
  EXPECT_EQ(estimate_memory(1000, 1000, 256, five, 1).aggregate, 0u);
  // 3 bytes per pixel and disparity, plus per-pixel overheads (images, codes, maps: 64 bytes;
  // per-pass minima: 2 bytes a pass) and line buffers: below 15% at 256 disparities.
  EXPECT_LT(m.total(), 1.15 * 3 * 256e6);
  o.memory_limit_mb = 500;
  const Error e = diastereo::test::error_from([&] { check_memory(m, o, 1000, 1000, 256); });
  EXPECT_EQ(e.kind(), ErrorKind::Resource);
  const std::string what = e.what();
  EXPECT_NE(what.find("memory_limit_mb 500"), std::string::npos) << what;
  EXPECT_NE(what.find("tile"), std::string::npos) << what;
  EXPECT_NE(what.find("narrow"), std::string::npos) << what;
  // match_sgm checks before it allocates anything.
  const Pair p = test::slanted_pair(64, 32, 3, 0);
  o.memory_limit_mb = 1;
  EXPECT_EQ(diastereo::test::error_from([&] {
              match_sgm(p.left, p.right, uniform_windows(64, 32, 0, 4000), o);
            }).kind(),
            ErrorKind::Resource);
}

TEST(Sgm, OptionsOutOfRangeAreUsageErrors) {
  const auto usage = [](const std::function<void(SgmOptions&)>& change) {
    SgmOptions o;
    change(o);
    return diastereo::test::error_from([&] { check_options(o); }).kind() == ErrorKind::Usage;
  };
  EXPECT_TRUE(usage([](SgmOptions& o) { o.census = {4, 5}; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.census = {11, 7}; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.paths = 6; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.mgm = true, o.paths = 16; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.mgm = true, o.mgm_neighbours = 5; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.p1 = 40, o.p2 = 8; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.p2 = 5000; }));  // 16-bit sums would overflow
  EXPECT_TRUE(usage([](SgmOptions& o) { o.uniqueness = 0; }));
  EXPECT_TRUE(usage([](SgmOptions& o) { o.memory_limit_mb = 0; }));
  SgmOptions fine;
  fine.census = {9, 7};
  fine.paths = 16;
  EXPECT_NO_THROW(check_options(fine));
  // P1 and P2 are on the 5×5 scale: 62 bits instead of 24 scale them by 62/24.
  const AggregationOptions a = aggregation_options(fine);
  EXPECT_EQ(a.p1, 21);
  EXPECT_EQ(a.p2, 83);
}

TEST(Sgm, UniquenessRejectsAmbiguousPixels) {
  // Two unrelated noise images: no candidate is really better than the others, which the test
  // must notice; a true pair is unambiguous. (Periodic or flat images would not do: SGM's paths
  // carry the preference of the image border, where candidates leave the image, all the way.)
  const int w = 96, h = 48;
  const auto noise = [](unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(1000, 30);
    return test::render(96, 48, [&](int, int) { return n(rng); });
  };
  SgmOptions o = raw_options();
  o.uniqueness = 0.95;
  const DisparityWindows win = uniform_windows(w, h, 0, 23);
  const SgmResult unrelated = match_sgm(noise(1), noise(2), win, o);
  const Pair p = test::slanted_pair(w, h, 5, 0);
  const SgmResult textured = match_sgm(p.left, p.right, win, o);
  std::printf("[ uniqueness ] rejected: %zu of %d unrelated, %zu of %d true\n",
              unrelated.stats.not_unique, w * h, textured.stats.not_unique, w * h);
  // Measured: 26% and 0.2%. SGM's smoothing makes even noise look partly decided, so the test
  // asks for the contrast, not for a rejection of every unrelated pixel.
  EXPECT_GT(unrelated.stats.not_unique, 0.2 * w * h);
  EXPECT_LT(textured.stats.not_unique, 0.01 * w * h);
  o.uniqueness = 1;  // off
  EXPECT_EQ(match_sgm(noise(1), noise(2), win, o).stats.not_unique, 0u);
}

TEST(Sgm, LeftRightCheckInvalidatesOcclusions) {
  const Pair p = test::occlusion_pair(128, 96, 50, 90, 24, 72, 4, 16);
  // The defaults (with the check, median and speckle filter), but a speckle filter and a
  // uniqueness test that do not take the occluded strip out on their own: the check must.
  SgmOptions o;
  o.speckle_size = 25;
  o.uniqueness = 1;
  const SgmResult r = match_sgm(p.left, p.right, uniform_windows(128, 96, 0, 24), o);
  int occluded = 0, occluded_nan = 0;
  for (int y = 28; y < 68; ++y)
    for (int x = 38; x < 50; ++x) {
      if (std::isfinite(p.truth(x, y))) continue;
      ++occluded;
      occluded_nan += !std::isfinite(r.disparity(x, y));
    }
  const Errors visible = compare(r.disparity, p.truth, 8);
  std::printf("[ occlusion  ] %d/%d occluded pixels NaN; visible: %d/%d valid, %d exact-ish\n",
              occluded_nan, occluded, visible.valid, visible.compared, visible.exact);
  EXPECT_EQ(occluded, 40 * 12);
  EXPECT_GT(occluded_nan, 0.9 * occluded);
  EXPECT_GT(visible.valid, 0.9 * visible.compared);

  o.left_right = false;
  const SgmResult unchecked = match_sgm(p.left, p.right, uniform_windows(128, 96, 0, 24), o);
  int unchecked_nan = 0;
  for (int y = 28; y < 68; ++y)
    for (int x = 38; x < 50; ++x)
      unchecked_nan += !std::isfinite(p.truth(x, y)) && !std::isfinite(unchecked.disparity(x, y));
  EXPECT_LT(unchecked_nan, 0.5 * occluded) << "the check, not the other filters, must do it";
}

}  // namespace
}  // namespace diastereo::stereo
