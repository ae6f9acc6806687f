// Descriptor matching and geometric filters: what the ratio test, the mutual check, F-RANSAC
// and the epipolar band remove, and that the result never depends on threads or runs.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <random>

#include "diastereo/match/descriptor_match.hpp"
#include "diastereo/match/filters.hpp"
#include "diastereo/match/matcher.hpp"
#include "match/texture.hpp"
#include "support/test_support.hpp"

namespace diastereo::match {
namespace {

using fixtures::SineTexture;

// The left half is unique texture, the right half one 32 × 32 tile repeated: every feature
// there has exact twins 32 px away. The right image is the left one moved by (3, 2).
ImageF half_repeated(const SineTexture& unique, const SineTexture& tile, int dx, int dy) {
  constexpr int kSize = 320, kPeriod = 32;
  ImageF out(kSize, kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const int sx = x - dx, sy = y - dy;
      const double v = sx < kSize / 2 ? unique(sx, sy)
                                      : tile(((sx % kPeriod) + kPeriod) % kPeriod,
                                             ((sy % kPeriod) + kPeriod) % kPeriod);
      out(x, y) = static_cast<float>(1000 + 40 * v);
    }
  return out;
}

struct Outcome {
  std::size_t good = 0, wrong = 0;
  double wrong_share() const { return good + wrong ? double(wrong) / double(good + wrong) : 0; }
};

Outcome judge(const Matches& matches, double dx, double dy) {
  Outcome o;
  for (const Match& m : matches)
    (std::hypot(m.right.x - m.left.x - dx, m.right.y - m.left.y - dy) < 1.0 ? o.good : o.wrong)++;
  return o;
}

TEST(DescriptorMatching, RatioAndMutualChecksRemoveTheTwinsOfRepeatedTexture) {
  const SineTexture unique(21), tile(22, 120);
  const ImageF left = half_repeated(unique, tile, 0, 0), right = half_repeated(unique, tile, 3, 2);
  FeatureOptions fo;
  const Features lf = detect_features(left, fo), rf = detect_features(right, fo);
  const auto run = [&](double ratio, bool mutual) {
    DescriptorMatchOptions o;
    o.ratio = ratio;
    o.mutual = mutual;
    return judge(match_descriptors(lf, rf, o), 3, 2);
  };
  const Outcome raw = run(1.0, false), ratio = run(0.8, false), mutual = run(1.0, true),
                both = run(0.8, true);
  std::printf("wrong / good: raw %zu / %zu, ratio %zu / %zu, mutual %zu / %zu, both %zu / %zu\n",
              raw.wrong, raw.good, ratio.wrong, ratio.good, mutual.wrong, mutual.good, both.wrong,
              both.good);
  EXPECT_GT(raw.wrong_share(), 0.25);  // nearest neighbours alone pick twins
  EXPECT_LT(ratio.wrong_share(), 0.25 * raw.wrong_share());
  EXPECT_LT(mutual.wrong, raw.wrong);
  EXPECT_LE(both.wrong, ratio.wrong);
  EXPECT_LT(both.wrong_share(), 0.05);
  EXPECT_GT(both.good, raw.good / 2);  // the unique half survives
}

// Two affine cameras looking at random 3D points: exact matches obeying one fundamental matrix.
Matches affine_pair(int count, unsigned seed, double noise_px) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  // A normal distribution needs a positive sigma (libstdc++ asserts it): noise 0 draws nothing.
  std::normal_distribution<double> normal(0, noise_px > 0 ? noise_px : 1);
  auto n = [&](std::mt19937& g) { return noise_px > 0 ? normal(g) : 0.0; };
  Matches out;
  for (int i = 0; i < count; ++i) {
    const double X = 1000 * u(rng), Y = 1000 * u(rng), Z = 100 * u(rng);
    const Point2 l{X + 0.30 * Z, Y - 0.10 * Z};
    const Point2 r{0.98 * X + 0.02 * Y - 0.25 * Z + 20 + n(rng),
                   -0.01 * X + 1.01 * Y + 0.15 * Z - 5 + n(rng)};
    out.push_back({l, r, 1.0});
  }
  return out;
}

TEST(GeometricFilters, RansacRemovesInjectedOutliers) {
  Matches matches = affine_pair(400, 1, 0.1);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 1000);
  for (int i = 0; i < 150; ++i) matches.push_back({{u(rng), u(rng)}, {u(rng), u(rng)}, 0.0});
  RansacReport report;
  const Matches kept = keep_fundamental_inliers(matches, {}, &report);
  EXPECT_TRUE(report.applied);
  std::size_t inliers = 0, outliers = 0;
  for (const Match& m : kept) (m.score > 0 ? inliers : outliers)++;
  std::printf("kept %zu of 400 inliers and %zu of 150 outliers\n", inliers, outliers);
  EXPECT_GE(inliers, 380u);
  EXPECT_LE(outliers, 3u);
}

TEST(GeometricFilters, RansacLeavesFewerThanEightMatchesAlone) {
  const Matches few = affine_pair(7, 3, 0.0);
  RansacReport report;
  EXPECT_EQ(keep_fundamental_inliers(few, {}, &report).size(), 7u);
  EXPECT_FALSE(report.applied);
  EXPECT_NE(report.note.find("fewer than 8"), std::string::npos) << report.note;
}

TEST(GeometricFilters, EpipolarBandKeepsOnlyMatchesNearTheLine) {
  // Horizontal epipolar lines: y_right = y_left (a = 0, b = 1, c = 0, d = -1, e = 0).
  const AffineFundamental f{0, 1, 0, -1, 0};
  const Matches matches = {
      {{10, 10}, {50, 12}, 0}, {{10, 10}, {-30, 19.9}, 0}, {{10, 10}, {10, 20.1}, 0}};
  const Matches kept = keep_within_epipolar_band(matches, f, 10);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[1].right.y, 19.9);
}

bool identical(const Matches& a, const Matches& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(a[i].left == b[i].left && a[i].right == b[i].right && a[i].score == b[i].score))
      return false;
  return true;
}

struct Variant {
  FeatureMethod method;
  bool flann;
};

class Determinism : public ::testing::TestWithParam<Variant> {};

INSTANTIATE_TEST_SUITE_P(
    Match, Determinism,
    ::testing::Values(Variant{FeatureMethod::Sift, false}, Variant{FeatureMethod::Sift, true},
                      Variant{FeatureMethod::Akaze, false}, Variant{FeatureMethod::Akaze, true}),
    [](const auto& info) {
      return std::string(to_string(info.param.method)) + (info.param.flann ? "_flann" : "_exact");
    });

TEST_P(Determinism, SameMatchesTwiceAndWhateverOpenCvsThreadCount) {
  const SineTexture texture(31);
  const ImageF left = texture.render(300, 300), right = texture.render(300, 300, 4.4, 1.7);
  PairMatchOptions o;
  o.features.method = GetParam().method;
  o.matching.flann = GetParam().flann;
  const int saved = cv::getNumThreads();
  cv::setNumThreads(1);
  const Matches one = match_images(left, right, o).matches;
  cv::setNumThreads(4);
  const Matches two = match_images(left, right, o).matches;
  const Matches again = match_images(left, right, o).matches;
  cv::setNumThreads(saved);
  ASSERT_GT(one.size(), 100u);
  EXPECT_TRUE(identical(one, two));
  EXPECT_TRUE(identical(two, again));
  EXPECT_TRUE(std::is_sorted(one.begin(), one.end(), [](const Match& a, const Match& b) {
    return std::make_pair(a.left.y, a.left.x) < std::make_pair(b.left.y, b.left.x);
  }));
}

TEST(MatchStats, CountTheMatchesAfterEveryStage) {
  const SineTexture texture(41);
  const MatchResult r = match_images(texture.render(256, 256), texture.render(256, 256, 2, 2), {});
  const MatchStats& s = r.stats;
  EXPECT_EQ(s.method, "sift");
  EXPECT_GE(s.keypoints_left, s.after_ratio);
  EXPECT_GE(s.after_ratio, s.after_mutual);
  EXPECT_GE(s.after_mutual, s.after_ransac);
  EXPECT_FALSE(s.after_rpc_filter);
  EXPECT_TRUE(s.ransac_applied);
  EXPECT_EQ(s.matches, r.matches.size());
  const nlohmann::json j = to_json(s);
  EXPECT_TRUE(j["after_rpc_filter"].is_null());
  EXPECT_EQ(j["after_mutual"], s.after_mutual);
  // Without RPCs the RPC filter cannot run: an input error, not a silent no-op.
  PairMatchOptions with_rpc;
  with_rpc.rpc_filter = true;
  EXPECT_EQ(diastereo::test::error_from([&] {
              match_images(texture.render(64, 64), texture.render(64, 64), with_rpc);
            }).kind(),
            ErrorKind::Input);
}

}  // namespace
}  // namespace diastereo::match
