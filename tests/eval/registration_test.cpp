// Multiscale NCC registration (docs/design/evaluation.md §6.2) and the metrics over the aligned
// DSM.

#include "diastereo/eval/registration.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/eval/metrics.hpp"
#include "eval/dsm_fixture.hpp"

namespace diastereo::eval {
namespace {

using test::shifted;
using test::town_dsm;

TEST(Registration, GtAgainstItselfGivesZeroShiftAndZeroErrors) {
  const ImageF gt = town_dsm(256, 240);
  const Registration r = register_dsm(gt, gt, {});
  EXPECT_EQ(r.dx, 0);
  EXPECT_EQ(r.dy, 0);
  EXPECT_DOUBLE_EQ(r.dz, 0);
  EXPECT_NEAR(r.ncc, 1.0, 1e-12);
  EXPECT_FALSE(r.beyond_search_range);
  const DsmMetrics m = dsm_metrics(gt, apply_registration(gt, r));
  EXPECT_EQ(*m.mae, 0);
  EXPECT_EQ(*m.rmse, 0);
  EXPECT_EQ(*m.nmad, 0);
  EXPECT_EQ(*m.completeness, 1);
}

// 256×240: levels 60 → 120 → 240 (halve while the smaller side > 100), reach 5 + 10 + 20 = 35.
TEST(Registration, RecoversAShiftAndAVerticalOffset) {
  const ImageF gt = town_dsm(256, 240);
  for (const auto& [dx, dy] : {std::pair{7, -4}, {-13, 22}, {31, 3}, {0, -1}}) {
    const ImageF pred = shifted(gt, dx, dy, 2.5f);
    for (bool quirk : {false, true}) {
      const Registration r = register_dsm(gt, pred, {5, 100, quirk});
      EXPECT_EQ(r.dx, dx) << dx << "," << dy << " quirk " << quirk;
      EXPECT_EQ(r.dy, dy) << dx << "," << dy << " quirk " << quirk;
      EXPECT_NEAR(r.dz, -2.5, 1e-5);
      EXPECT_EQ(r.levels, 3);
      EXPECT_EQ(r.reach, 35);
      EXPECT_FALSE(r.beyond_search_range);
      const DsmMetrics m = dsm_metrics(gt, apply_registration(pred, r));
      EXPECT_LT(*m.mae, 1e-5);
    }
  }
}

TEST(Registration, AShiftBeyondTheSearchRangeIsReportedAsSuch) {
  const ImageF gt = town_dsm(256, 240);
  const Registration r = register_dsm(gt, shifted(gt, 50, 0, 0), {});
  EXPECT_TRUE(r.beyond_search_range);
  EXPECT_LE(std::abs(r.dx), r.reach);
  // Inside the range, even near its end, it is not.
  EXPECT_FALSE(register_dsm(gt, shifted(gt, 28, -6, 0), {}).beyond_search_range);
}

TEST(Registration, WithoutPyramidTheSearchIsTheRadius) {
  const ImageF gt = town_dsm(90, 90);  // smaller side ≤ 100: one level
  const Registration r = register_dsm(gt, shifted(gt, -3, 5, 1.0f), {});
  EXPECT_EQ(r.levels, 1);
  EXPECT_EQ(r.reach, 5);
  EXPECT_EQ(r.dx, -3);
  EXPECT_EQ(r.dy, 5);
  EXPECT_NEAR(r.dz, -1.0, 1e-5);
}

// The quirk starts each 2×2 block at (min(2x+1, w−1), min(2y+1, h−1)).
TEST(Registration, DownsampleAndItsPaperQuirk) {
  ImageF img(3, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) img(x, y) = static_cast<float>(10 * y + x);
  const ImageF plain = downsample2x(img, false);
  ASSERT_EQ(plain.width(), 2);
  ASSERT_EQ(plain.height(), 1);
  EXPECT_FLOAT_EQ(plain(0, 0), (0 + 1 + 10 + 11) / 4.0f);
  EXPECT_FLOAT_EQ(plain(1, 0), (2 + 12) / 2.0f);
  const ImageF quirk = downsample2x(img, true);
  EXPECT_FLOAT_EQ(quirk(0, 0), (11 + 12) / 2.0f);  // block at (1, 1)
  EXPECT_FLOAT_EQ(quirk(1, 0), 12.0f);             // block at (2, 1)
  img(0, 0) = NAN;
  EXPECT_FLOAT_EQ(downsample2x(img, false)(0, 0), (1 + 10 + 11) / 3.0f);
}

TEST(Registration, UndefinedNccKeepsTheShiftAtZero) {
  const ImageF flat(128, 128, 1, 5.0f);  // no variance: NCC undefined everywhere
  const Registration r = register_dsm(flat, flat, {});
  EXPECT_EQ(r.dx, 0);
  EXPECT_EQ(r.dy, 0);
  EXPECT_TRUE(std::isnan(r.ncc));
}

TEST(Metrics, KnownErrors) {
  ImageF gt(5, 1, 1, 0.0f), pred(5, 1);
  const float e[5] = {1, -1, 2, 0.5f, NAN};
  for (int i = 0; i < 5; ++i) pred(i, 0) = e[i];
  gt(4, 0) = 3;  // valid GT, no prediction: counts against completeness only
  const DsmMetrics m = dsm_metrics(gt, pred);
  EXPECT_EQ(m.covalid, 4);
  EXPECT_EQ(m.gt_valid, 5);
  EXPECT_DOUBLE_EQ(*m.mae, 4.5 / 4);
  EXPECT_DOUBLE_EQ(*m.rmse, std::sqrt(6.25 / 4));
  EXPECT_DOUBLE_EQ(*m.median_abs, 1.0);        // |e| = 0.5, 1, 1, 2
  EXPECT_DOUBLE_EQ(*m.nmad, 1.4826 * 0.75);    // median e 0.75; |e − 0.75| median 0.75
  EXPECT_DOUBLE_EQ(*m.completeness, 1.0 / 5);  // only |0.5| < 1 m
  EXPECT_DOUBLE_EQ(*m.mean_signed, 2.5 / 4);
}

TEST(Metrics, NoCommonCellLeavesTheMetricsUndefined) {
  const DsmMetrics m = dsm_metrics(ImageF(4, 4, 1, 1.0f), ImageF(4, 4, 1, NAN));
  EXPECT_FALSE(m.mae.has_value());
  EXPECT_FALSE(m.rmse.has_value());
  EXPECT_EQ(*m.completeness, 0.0);
}

}  // namespace
}  // namespace diastereo::eval
