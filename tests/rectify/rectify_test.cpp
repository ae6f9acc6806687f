// Rectification on synthetic pairs whose exact correspondences are known (xyz rasters), with a
// matcher that returns those exact correspondences: the geometry is tested on its own, without
// any feature matcher's errors.

#include "diastereo/rectify/rectify.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/rectify_pair.hpp"
#include "support/synthetic_truth.hpp"
#include "support/test_support.hpp"

namespace diastereo::rectify {
namespace {

namespace fs = std::filesystem;

using test::Truth;

using SyntheticPair = test::RectifyPair;

SyntheticPair make_pair(const fs::path& dir, const synth::DatasetSpec& spec, bool swap = false) {
  return test::make_rectify_pair(dir, spec, swap);
}

// Runs the whole algorithm with the exact correspondences as the "matcher".
Rectification rectify_with_truth(const SyntheticPair& p, const RectifyOptions& options = {},
                                 bool no_matches = false) {
  Rectification preliminary;
  const PreliminaryWarp warp = [&](const Rectification& r) {
    preliminary = r;
    return std::pair<ImageF, ImageF>{};
  };
  const RectifiedMatcher matcher = [&](const ImageF&, const ImageF&) {
    match::Matches out;
    if (no_matches) return out;
    for (const match::Match& m : p.truth.pairs)
      out.push_back({preliminary.h_left.apply(m.left), preliminary.h_right.apply(m.right), 1.0});
    return out;
  };
  return rectify_pair(p.inputs, options, warp, matcher, Execution{});
}

struct Rectified {
  std::vector<double> vertical, disparity;
};

Rectified apply(const Rectification& r, const Truth& t) {
  Rectified out;
  for (const match::Match& m : t.pairs) {
    const Point2 l = r.h_left.apply(m.left), q = r.h_right.apply(m.right);
    out.vertical.push_back(l.y - q.y);
    out.disparity.push_back(l.x - q.x);
  }
  return out;
}

double quantile_abs(std::vector<double> v, double q) {
  for (double& x : v) x = std::abs(x);
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

// Least-squares slope of disparity against height, and the share of variance it explains.
std::pair<double, double> disparity_height_fit(const std::vector<double>& d,
                                               const std::vector<double>& h) {
  const double n = d.size();
  double mh = 0, md = 0;
  for (std::size_t i = 0; i < d.size(); ++i) mh += h[i] / n, md += d[i] / n;
  double shh = 0, shd = 0, sdd = 0;
  for (std::size_t i = 0; i < d.size(); ++i)
    shh += (h[i] - mh) * (h[i] - mh), shd += (h[i] - mh) * (d[i] - md),
        sdd += (d[i] - md) * (d[i] - md);
  return {shd / shh, shd * shd / (shh * sdd)};
}

void expect_rectified(const Rectification& r, const Truth& t, double vertical_median,
                      double vertical_p99) {
  ASSERT_GT(t.pairs.size(), 2000u);
  const Rectified x = apply(r, t);
  EXPECT_LT(quantile_abs(x.vertical, 0.5), vertical_median);
  EXPECT_LT(quantile_abs(x.vertical, 0.99), vertical_p99);
  const auto [dlo, dhi] = std::minmax_element(x.disparity.begin(), x.disparity.end());
  EXPECT_GT(*dlo, 0.0);
  EXPECT_GE(*dlo, r.d_min);
  EXPECT_LE(*dhi, r.d_max);
  const auto [slope, r2] = disparity_height_fit(x.disparity, t.heights);
  std::printf(
      "[ rectified  ] %zu exact matches: |vL-vR| median %.4f px, p99 %.4f px; d in [%.1f, %.1f] "
      "within "
      "[%.1f, %.1f]; %.3f px/m (R² %.4f); flipped %d\n",
      t.pairs.size(), quantile_abs(x.vertical, 0.5), quantile_abs(x.vertical, 0.99), *dlo, *dhi,
      r.d_min, r.d_max, slope, r2, r.flipped);
  EXPECT_GT(slope, 0.1) << "disparity must grow with altitude (px per m)";
  EXPECT_GT(r2, 0.99);
}

TEST(Rectify, SynchronicPairRowsAlignAndDisparityGrowsWithHeight) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const Rectification r = rectify_with_truth(p);
  EXPECT_TRUE(r.fallback.empty()) << r.fallback;
  EXPECT_LT(r.rpc_epipolar_rms_px, 0.05);
  expect_rectified(r, p.truth, 0.05, 0.2);
  EXPECT_NEAR(r.after.median, 0.0, 1e-9);  // s makes the median vertical residual zero
}

TEST(Rectify, VerticalCorrectionRemovesAPointingBias) {
  test::ScratchDir dir;
  synth::DatasetSpec spec = synth::preset_spec("synchronic");
  spec.views[1].rpc_bias_x_px = 1.5;
  spec.views[1].rpc_bias_y_px = -3.0;
  const SyntheticPair p = make_pair(dir.path(), spec);
  // Without the matches' vertical correction, the biased RPC leaves rows misaligned.
  const Rectification rpc_only = rpc_rectification(p.inputs, {});
  EXPECT_GT(quantile_abs(apply(rpc_only, p.truth).vertical, 0.5), 1.0);
  const Rectification r = rectify_with_truth(p);
  EXPECT_GT(std::abs(r.before.median), 1.0);
  EXPECT_LT(std::abs(r.after.median), 1e-9);
  expect_rectified(r, p.truth, 0.1, 0.3);
}

TEST(Rectify, PolarityFlipKeepsDisparityGrowingWithHeight) {
  test::ScratchDir a, b;
  const Rectification forward =
      rectify_with_truth(make_pair(a.path(), synth::preset_spec("synchronic")));
  const SyntheticPair swapped = make_pair(b.path(), synth::preset_spec("synchronic"), true);
  const Rectification backward = rectify_with_truth(swapped);
  // Swapping the images reverses the raw disparity sign: exactly one order needs the flip.
  EXPECT_NE(forward.flipped, backward.flipped);
  expect_rectified(backward, swapped.truth, 0.05, 0.2);
}

TEST(Rectify, TooFewMatchesFallsBackToTheAltitudeRange) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("diachronic"));
  RectifyOptions options;
  options.h_min = -40;  // the scene spans about −28 to +40 m
  options.h_max = 60;
  const Rectification r = rectify_with_truth(p, options, true);
  EXPECT_FALSE(r.fallback.empty());
  EXPECT_EQ(r.vertical_s, 0.0);
  const Rectified x = apply(r, p.truth);
  for (double d : x.disparity) {
    ASSERT_GE(d, r.d_min);
    ASSERT_LE(d, r.d_max);
  }
}

TEST(Rectify, IdenticalViewsAreRefused) {
  test::ScratchDir dir;
  SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  p.inputs.right_rpc = p.inputs.left_rpc;
  const Error e = test::error_from([&] { rpc_rectification(p.inputs, {}); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
}

TEST(Rectify, RoiOutsideTheImageAndNoOverlapAreRefused) {
  test::ScratchDir dir;
  SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  RectifyOptions outside;
  outside.roi = Box{1000, 1000, 100, 100};
  const Error e = test::error_from([&] { rpc_rectification(p.inputs, outside); });
  EXPECT_NE(std::string(e.what()).find("outside the left image"), std::string::npos) << e.what();
  p.inputs.right_rpc.lon_offset += 0.5;  // the right image now looks 50 km away
  const Error far = test::error_from([&] { rpc_rectification(p.inputs, {}); });
  EXPECT_NE(std::string(far.what()).find("do not overlap"), std::string::npos) << far.what();
}

}  // namespace
}  // namespace diastereo::rectify

#include "diastereo/rectify/dem_range.hpp"

namespace diastereo::rectify {
namespace {

TEST(DemRange, CoversTheSceneHeightsWithTheMargin) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const ImageF gt = io::read_raster(dir / "gt_dsm.tif");
  const auto [lo, hi] = std::minmax_element(gt.values().begin(), gt.values().end());
  const Rectification r = rpc_rectification(p.inputs, {});
  const auto [dem_lo, dem_hi] =
      dem_altitude_range(io::DemSource{dir / "gt_dsm.tif", ""}, p.inputs.left_rpc, r.roi, 20.0);
  // The ROI's ground covers the whole tile here, so the DEM's extremes are the tile's.
  EXPECT_NEAR(dem_lo, *lo - 20.0, 1e-3);
  EXPECT_NEAR(dem_hi, *hi + 20.0, 1e-3);
}

TEST(DemRange, DemWithoutGeoreferencingIsRefused) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  io::write_raster(dir / "plain.tif", ImageF(10, 10, 1, 5.0f));
  const Error e = test::error_from([&] {
    dem_altitude_range(io::DemSource{dir / "plain.tif", ""}, p.inputs.left_rpc, {0, 0, 100, 100});
  });
  EXPECT_NE(std::string(e.what()).find("georeferencing"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace diastereo::rectify
