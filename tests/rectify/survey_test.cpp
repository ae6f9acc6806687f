// The pair survey and the tile rectification it feeds, on synthetic pairs whose exact
// correspondences are known: the survey's matcher returns them, so what is tested is the
// geometry (triangulated heights, ranges, the vertical correction), not a feature matcher.

#include "diastereo/rectify/survey.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "diastereo/rpc/read.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/rectify_pair.hpp"
#include "support/synthetic_truth.hpp"
#include "support/test_support.hpp"

namespace diastereo::rectify {
namespace {

namespace fs = std::filesystem;

using SyntheticPair = test::RectifyPair;

SyntheticPair make_pair(const fs::path& dir, const synth::DatasetSpec& spec, bool swap = false) {
  return test::make_rectify_pair(dir, spec, swap);
}

// The survey with the exact correspondences as the matcher's output (in the overview's frame),
// less those for which `drop` is true.
template <class Drop>
PairSurvey survey_with_truth(const SyntheticPair& p, SurveyOptions options, Drop drop) {
  Homography to_canvas[2];
  const CanvasWarp warp = [&](int image, const Homography& h, int, int) {
    to_canvas[image] = h;
    return ImageF{};
  };
  const RectifiedMatcher matcher = [&](const ImageF&, const ImageF&) {
    match::Matches out;
    for (const match::Match& m : p.truth.pairs)
      if (!drop(m)) out.push_back({to_canvas[0].apply(m.left), to_canvas[1].apply(m.right)});
    return out;
  };
  return survey_pair(p.inputs, options, warp, matcher);
}

PairSurvey survey_with_truth(const SyntheticPair& p, SurveyOptions options = {}) {
  return survey_with_truth(p, options, [](const match::Match&) { return false; });
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * double(v.size() - 1))];
}

bool in_box(const Box& b, const Point2& p) {
  return p.x >= b.x && p.y >= b.y && p.x <= b.x + b.width && p.y <= b.y + b.height;
}

TEST(Survey, HeightsOfTheMatchesAreTheScenesAndBoundItsRange) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const PairSurvey s = survey_with_truth(p);
  ASSERT_GT(p.truth.pairs.size(), 2000u);
  EXPECT_EQ(s.range_source, "matches");
  EXPECT_TRUE(s.warning.empty());
  EXPECT_EQ(s.overview_factor, 1);
  // The exact matches are kept but for the odd lone feature whose height no other supports
  // (SurveyHeightSupport), and each triangulates back to its own height.
  ASSERT_GE(s.matches.size(), p.truth.pairs.size() * 999 / 1000);
  std::vector<double> dh;
  for (std::size_t i = 0, t = 0; i < s.matches.size(); ++i, ++t) {
    while (t < p.truth.pairs.size() &&
           std::hypot(p.truth.pairs[t].left.x - s.matches[i].left.x,
                      p.truth.pairs[t].left.y - s.matches[i].left.y) > 1e-6)
      ++t;
    ASSERT_LT(t, p.truth.pairs.size());
    dh.push_back(std::abs(s.matches[i].h - p.truth.heights[t]));
  }
  EXPECT_LT(quantile(dh, 0.99), 0.01);
  EXPECT_LT(std::abs(s.residual_median_px), 0.01);  // unbiased RPCs: no pointing error
  const double lo = quantile(p.truth.heights, 0.005), hi = quantile(p.truth.heights, 0.995);
  EXPECT_NEAR(s.heights[0], lo, 0.5);
  EXPECT_NEAR(s.heights[1], hi, 0.5);
  const double margin = std::max(20.0, 0.2 * (hi - lo));
  EXPECT_NEAR(s.altitude_range[0], s.heights[0] - margin, 1e-9);
  EXPECT_NEAR(s.altitude_range[1], s.heights[1] + margin, 1e-9);
}

TEST(Survey, LargeRegionsAreMatchedOnAnOverview) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  SurveyOptions o;
  o.max_overview_pixels = 2e4;  // the 256² canvas then needs a factor of 2
  const PairSurvey s = survey_with_truth(p, o);
  EXPECT_EQ(s.overview_factor, 2);
  ASSERT_GE(s.matches.size(), p.truth.pairs.size() * 999 / 1000);
  // Mapped back to full-image pixels (the first match has support).
  EXPECT_NEAR(s.matches[0].left.x, p.truth.pairs[0].left.x, 1e-6);
  EXPECT_NEAR(s.matches[0].right.y, p.truth.pairs[0].right.y, 1e-6);
}

TEST(Survey, GivenRangeIsAlwaysCoveredAndTheMatchesWidenIt) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const PairSurvey free = survey_with_truth(p);
  SurveyOptions narrow;
  narrow.h_min = -5;  // inside the scene's heights: the matches see beyond it
  narrow.h_max = 10;
  const PairSurvey a = survey_with_truth(p, narrow);
  EXPECT_EQ(a.range_source, "matches");
  // The matches' quantiles (no margin: the given range is the user's margin) where they exceed.
  EXPECT_NEAR(a.altitude_range[0], free.heights[0], 1e-6);
  EXPECT_NEAR(a.altitude_range[1], free.heights[1], 1e-6);
  EXPECT_TRUE(a.warning.empty());
  SurveyOptions wide;
  wide.h_min = -200;
  wide.h_max = 300;
  const PairSurvey b = survey_with_truth(p, wide);
  EXPECT_DOUBLE_EQ(b.altitude_range[0], -200);
  EXPECT_DOUBLE_EQ(b.altitude_range[1], 300);
  SurveyOptions apart;  // meets none of the matches: both are searched, and a warning says so
  apart.h_min = 500;
  apart.h_max = 600;
  const PairSurvey c = survey_with_truth(p, apart);
  EXPECT_NEAR(c.altitude_range[0], free.heights[0], 1e-6);
  EXPECT_DOUBLE_EQ(c.altitude_range[1], 600);
  EXPECT_NE(c.warning.find("outside the given altitude range"), std::string::npos) << c.warning;
}

TEST(Survey, TooFewMatchesTakeTheRpcRangeLoudly) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const PairSurvey s = survey_with_truth(p, {}, [](const match::Match& m) {
    return m.left.x > 10 || m.left.y > 10;  // a handful left
  });
  EXPECT_LT(s.matches.size(), 20u);
  EXPECT_EQ(s.range_source, "rpc");
  EXPECT_NE(s.warning.find("RPC's whole altitude range"), std::string::npos) << s.warning;
  const rpc::RpcModel& l = p.inputs.left_rpc;
  EXPECT_DOUBLE_EQ(s.altitude_range[0], l.alt_offset - std::abs(l.alt_scale));
  // A tile then says it fell back and makes no vertical correction.
  RectifyOptions t;
  t.roi = Box{64, 64, 128, 128};
  const Rectification r = rectify_tile(p.inputs, t, s, TileRange::Local);
  EXPECT_EQ(r.range_source, "rpc");
  EXPECT_FALSE(r.fallback.empty());
  EXPECT_EQ(r.vertical_s, 0.0);
}

// The tile's canvas from the survey: the truth inside the tile lies on rows (the pointing bias
// removed) and within the disparity range, which is the tile's and not the whole RPC range.
void expect_tile_holds_its_truth(const SyntheticPair& p, const Rectification& r, const Box& tile) {
  std::vector<double> vertical;
  int inside = 0;
  for (const match::Match& m : p.truth.pairs) {
    if (!in_box(tile, m.left)) continue;
    ++inside;
    const Point2 a = r.h_left.apply(m.left), b = r.h_right.apply(m.right);
    vertical.push_back(std::abs(a.y - b.y));
    ASSERT_GE(a.x - b.x, r.d_min) << m.left.x << "," << m.left.y;
    ASSERT_LE(a.x - b.x, r.d_max) << m.left.x << "," << m.left.y;
  }
  ASSERT_GT(inside, 150);
  EXPECT_LT(quantile(vertical, 0.5), 0.1);
  EXPECT_LT(quantile(vertical, 0.99), 0.3);
}

TEST(SurveyTile, VerticalCorrectionRemovesAPointingBias) {
  test::ScratchDir dir;
  synth::DatasetSpec spec = synth::preset_spec("synchronic");
  spec.views[1].rpc_bias_x_px = 1.5;
  spec.views[1].rpc_bias_y_px = -3.0;
  const SyntheticPair p = make_pair(dir.path(), spec);
  const PairSurvey s = survey_with_truth(p);
  EXPECT_GT(std::abs(s.residual_median_px), 1.0);  // the survey sees the bias
  RectifyOptions o;
  o.roi = Box{128, 0, 128, 128};
  const Rectification r = rectify_tile(p.inputs, o, s, TileRange::Local);
  EXPECT_EQ(r.range_source, "tile matches");
  EXPECT_GT(std::abs(r.vertical_s), 1.0);
  expect_tile_holds_its_truth(p, r, *o.roi);
  // The range is the tile's heights with margin, inside the pair's.
  EXPECT_GE(r.h_min, s.altitude_range[0] - 1e-9);
  EXPECT_LE(r.h_max, s.altitude_range[1] + 1e-9);
  // A window of the pair's canvas (its affine error here is below the threshold), at a
  // whole-pixel translation.
  EXPECT_LT(r.rpc_epipolar_rms_px, 0.05);
  EXPECT_EQ(r.translation_t, std::floor(r.translation_t));
}

TEST(SurveyTile, TileWithoutMatchesOfItsOwnTakesItsNeighbours) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("hard"));
  const Box tile{96, 96, 64, 64};
  // No survey match within 80 px of the tile: the neighbourhood must grow to find any.
  const Box hole{16, 16, 224, 224};
  const PairSurvey s =
      survey_with_truth(p, {}, [&](const match::Match& m) { return in_box(hole, m.left); });
  ASSERT_GE(s.matches.size(), 20u);
  RectifyOptions o;
  o.roi = tile;
  const Rectification r = rectify_tile(p.inputs, o, s, TileRange::Local);
  EXPECT_GT(r.range_context_px, 64.0);
  EXPECT_GE(r.range_matches, 20);
  expect_tile_holds_its_truth(p, r, tile);
}

TEST(SurveyTile, RetryRangeWidensThePairsRange) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const PairSurvey s = survey_with_truth(p);
  RectifyOptions o;
  o.roi = Box{0, 0, 128, 128};
  const auto [lo, hi] = retry_altitude_range(s, o);
  const double span = s.altitude_range[1] - s.altitude_range[0];
  EXPECT_NEAR(lo, s.altitude_range[0] - std::max(50.0, 0.5 * span), 1e-9);
  EXPECT_NEAR(hi, s.altitude_range[1] + std::max(50.0, 0.5 * span), 1e-9);
  const Rectification r = rectify_tile(p.inputs, o, s, TileRange::Pair);
  EXPECT_EQ(r.range_source, "pair range");
  EXPECT_NEAR(r.h_min, lo, 1e-9);
  expect_tile_holds_its_truth(p, r, *o.roi);
}

TEST(SurveyFile, RoundTripsAndIsReusedOnlyWithItsFingerprint) {
  test::ScratchDir dir;
  const SyntheticPair p = make_pair(dir.path(), synth::preset_spec("synchronic"));
  const PairSurvey s = survey_with_truth(p);
  const fs::path file = dir / "survey.json";
  write_survey(file, s, "abc", {"test", "0", "test", ""});
  const std::optional<PairSurvey> back = read_survey_if_current(file, "abc");
  ASSERT_TRUE(back);
  ASSERT_EQ(back->matches.size(), s.matches.size());
  EXPECT_DOUBLE_EQ(back->matches[7].h, s.matches[7].h);
  EXPECT_DOUBLE_EQ(back->altitude_range[1], s.altitude_range[1]);
  EXPECT_EQ(back->range_source, s.range_source);
  EXPECT_FALSE(read_survey_if_current(file, "another"));
  test::write_text(file, "{ damaged");
  EXPECT_FALSE(read_survey_if_current(file, "abc"));  // surveyed again, not an error
}

}  // namespace
}  // namespace diastereo::rectify

namespace diastereo::rectify {
namespace {

SurveyMatch at(double x, double y, double h, double m_per_px = 0.75) {
  SurveyMatch m;
  m.left = {x, y};
  m.right = {x - 50, y};
  m.h = h;
  m.m_per_px = m_per_px;
  return m;
}

std::vector<double> heights_of(const std::vector<SurveyMatch>& matches) {
  std::vector<double> h;
  for (const SurveyMatch& m : matches) h.push_back(m.h);
  return h;
}

// The hard preset's survey in miniature: ground, one tall roof seen by three features, and
// what the gate lets through: stray heights, one of them a SIFT twin (two keypoints 1 px apart).
TEST(SurveyHeightSupport, StrayHeightsGoTheRoofsFewMatchesStay) {
  std::vector<SurveyMatch> m;
  for (int i = 0; i < 10; ++i) m.push_back(at(40.0 * i, 300 + 7 * i, -26 + 0.1 * i));
  m.push_back(at(200, 100, 29.0));
  m.push_back(at(230, 110, 29.3));
  m.push_back(at(215, 140, 28.8));
  m.push_back(at(100, 400, 113));
  m.push_back(at(300, 50, -96));
  m.push_back(at(301, 50, -96.2));
  const std::vector<SurveyMatch> kept = keep_height_supported(m, HeightSupport{});
  std::vector<double> want;
  for (int i = 0; i < 10; ++i) want.push_back(-26 + 0.1 * i);
  want.insert(want.end(), {29.0, 29.3, 28.8});
  EXPECT_EQ(heights_of(kept), want);
}

TEST(SurveyHeightSupport, SupportIsWithinItsRadiusToleranceAndSlope) {
  const HeightSupport s;  // 512 px, 2 px of parallax + 0.1 px per px, distinct beyond 3 px
  // 2 px of parallax at 0.75 m/px is 1.5 m; 100 px apart add 10 px, 7.5 m.
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(10, 0, 2.2)}, s).size(), 2u);  // 2.25 m
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(10, 0, 2.4)}, s).size(), 0u);
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(100, 0, 8.9)}, s).size(), 2u);  // 9 m
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(100, 0, 9.1)}, s).size(), 0u);
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(0, 511, 0)}, s).size(), 2u);
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(0, 513, 0)}, s).size(), 0u);
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(2.9, 0, 0)}, s).size(), 0u);  // twins
  // The tolerance is in parallax: the match with the coarser height scale sets it.
  EXPECT_EQ(keep_height_supported({at(0, 0, 0, 0.75), at(10, 0, 5.9, 2.0)}, s).size(), 2u);
  // On an overview of factor 4 every pixel distance is 4 times larger.
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(10, 0, 0)}, s, 4).size(), 0u);  // twins
  EXPECT_EQ(keep_height_supported({at(0, 0, 0), at(40, 0, 8.9)}, s, 4).size(), 2u);
}

}  // namespace
}  // namespace diastereo::rectify
