// Keypoints: the pixel-centre convention, sub-pixel accuracy on exactly shifted textures, the
// stretch, masks, windows and the keypoint cap.

#include "diastereo/match/features.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/match/matcher.hpp"
#include "match/texture.hpp"
#include "support/test_support.hpp"

namespace diastereo::match {
namespace {

using fixtures::median;
using fixtures::SineTexture;

PairMatchOptions plain(FeatureMethod method) {
  PairMatchOptions o;
  o.features.method = method;
  o.ransac.reset();
  return o;
}

class BothMethods : public ::testing::TestWithParam<FeatureMethod> {};

INSTANTIATE_TEST_SUITE_P(Match, BothMethods,
                         ::testing::Values(FeatureMethod::Sift, FeatureMethod::Akaze),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST_P(BothMethods, ShiftedTextureGivesTheShiftToAFewHundredthsOfAPixel) {
  const SineTexture texture(11);
  const ImageF left = texture.render(384, 384);
  const ImageF right = texture.render(384, 384, 3.25, -1.5);
  const MatchResult r = match_images(left, right, plain(GetParam()));
  ASSERT_GT(r.matches.size(), 200u);
  std::vector<double> dx, dy;
  for (const Match& m : r.matches)
    dx.push_back(m.right.x - m.left.x), dy.push_back(m.right.y - m.left.y);
  std::printf("%s: %zu matches, median shift (%.4f, %.4f)\n", to_string(GetParam()),
              r.matches.size(), median(dx), median(dy));
  EXPECT_NEAR(median(dx), 3.25, 0.05);
  EXPECT_NEAR(median(dy), -1.5, 0.05);
}

// A shift cannot see a constant coordinate bias (it cancels); a half turn doubles it:
// x_right = W − 1 − x_left exactly when coordinates are pixel-centred.
TEST_P(BothMethods, CoordinatesArePixelCentred) {
  const ImageF left = SineTexture(5).render(320, 256);
  const ImageF right = fixtures::rotated_half_turn(left);
  const MatchResult r = match_images(left, right, plain(GetParam()));
  ASSERT_GT(r.matches.size(), 200u);
  std::vector<double> sx, sy;
  for (const Match& m : r.matches)
    sx.push_back(m.left.x + m.right.x), sy.push_back(m.left.y + m.right.y);
  std::printf("%s: x_left + x_right = %.4f, y_left + y_right = %.4f\n", to_string(GetParam()),
              median(sx), median(sy));
  // OpenCV's raw SIFT keypoints give 320 − 1 + 0.5 here (they sit 0.25 px off).
  EXPECT_NEAR(median(sx), 319.0, 0.02);
  EXPECT_NEAR(median(sy), 255.0, 0.02);
}

TEST(Features, AnAffineChangeOfValuesGivesTheSameKeypoints) {
  const ImageF image = SineTexture(3).render(200, 200);
  ImageF brighter = image;
  for (float& v : brighter.values()) v = 7.0f * v + 300.0f;  // another dtype range, same picture
  const Features a = detect_features(image, {}), b = detect_features(brighter, {});
  ASSERT_GT(a.size(), 50u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.point(i), b.point(i));
}

TEST(Features, ThreeBandsAreMatchedOnTheirLuminance) {
  const ImageF grey = SineTexture(3).render(160, 160);
  ImageF rgb(160, 160, 3);
  for (int b = 0; b < 3; ++b) std::copy_n(grey.data(), grey.band_size(), rgb.band_data(b));
  const ImageF lum = matching_band(rgb);
  for (std::size_t i = 0; i < grey.band_size(); ++i)
    ASSERT_NEAR(lum.data()[i], grey.data()[i], 1e-3);
  EXPECT_EQ(detect_features(rgb, {}).size(), detect_features(grey, {}).size());
}

TEST(Features, WindowsAndRoisGiveFullImageCoordinates) {
  const SineTexture texture(8);
  const ImageF whole = texture.render(300, 300);
  FeatureOptions roi;
  roi.roi = Window{100, 60, 150, 120};
  const Features in_roi = detect_features(whole, roi);
  ASSERT_GT(in_roi.size(), 20u);
  for (std::size_t i = 0; i < in_roi.size(); ++i) {
    const Point2 p = in_roi.point(i);
    EXPECT_TRUE(p.x >= 99 && p.x <= 250 && p.y >= 59 && p.y <= 180) << p.x << ", " << p.y;
  }
  // The same window as a chip read from the file, with its origin: the same keypoints.
  ImageF chip(150, 120);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 150; ++x) chip(x, y) = whole(100 + x, 60 + y);
  const Features from_chip = detect_features(chip, {}, {}, {100, 60});
  ASSERT_EQ(from_chip.size(), in_roi.size());
  for (std::size_t i = 0; i < in_roi.size(); ++i) EXPECT_EQ(from_chip.point(i), in_roi.point(i));
  FeatureOptions outside;
  outside.roi = Window{400, 400, 10, 10};
  EXPECT_EQ(diastereo::test::error_from([&] { detect_features(whole, outside); }).kind(),
            ErrorKind::Usage);
}

TEST(Features, MaskAndNanPixelsHostNoKeypoints) {
  ImageF image = SineTexture(9).render(240, 240);
  ImageU8 mask(240, 240, 1, 255);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 120; ++x) mask(x, y) = 0;  // left half off
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 240; ++x)
      if (y >= 180) image(x, y) = NAN;  // bottom quarter has no data
  const Features f = detect_features(image, {}, mask);
  ASSERT_GT(f.size(), 30u);
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_GE(f.point(i).x, 119.0);
    EXPECT_LT(f.point(i).y, 180 - 4);  // the NaN margin of 4 px
  }
  EXPECT_EQ(
      diastereo::test::error_from([&] { detect_features(image, {}, ImageU8(10, 10)); }).kind(),
      ErrorKind::Usage);
}

TEST_P(BothMethods, MaxKeypointsKeepsTheStrongestInAFixedOrder) {
  const ImageF image = SineTexture(4).render(256, 256);
  FeatureOptions all, capped;
  all.method = capped.method = GetParam();
  capped.max_keypoints = 50;
  const Features a = detect_features(image, all), c = detect_features(image, capped);
  ASSERT_GT(a.size(), 100u);
  ASSERT_EQ(c.size(), 50u);
  EXPECT_EQ(c.descriptors.rows, 50);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(c.point(i), a.point(i));
    EXPECT_EQ(cv::norm(c.descriptors.row(static_cast<int>(i)),
                       a.descriptors.row(static_cast<int>(i)), cv::NORM_L1),
              0.0);
    if (i > 0) {
      EXPECT_GE(c.keypoints[i - 1].response, c.keypoints[i].response);
    }
  }
}

}  // namespace
}  // namespace diastereo::match
