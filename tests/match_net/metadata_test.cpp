// diastereo.json parsing and the input geometry of keypoint models. These parts need no
// LibTorch, so this file compiles fast; the networks themselves are tested in models_test.cpp.
#include "diastereo/match_net/metadata.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "diastereo/match_net/preprocess.hpp"
#include "diastereo/net/error.hpp"
#include "support/net_errors.hpp"

namespace diastereo::match_net {
namespace {

using net::NetError;
using net::NetErrorKind;

using diastereo::test::net_error_from;

ModelMetadata with_resize(int long_side, int stride = 1) {
  ModelMetadata m;
  m.long_side = long_side;
  m.stride = stride;
  return m;
}

// ---------------------------------------------------------------------------------------------
// plan_input: the long-side rule, per-axis scales, padding.

TEST(PlanInput, LongSideRuleTruncatesTheShortSideLikeKornia) {
  // 16 / 1.5 = 10.67: kornia's int() gives 10 where rounding would give 11.
  const InputPlan plan = plan_input(with_resize(16), 30, 20);
  EXPECT_EQ(plan.resized_width, 16);
  EXPECT_EQ(plan.resized_height, 10);
  EXPECT_DOUBLE_EQ(plan.scale_x, 16.0 / 30.0);
  EXPECT_DOUBLE_EQ(plan.scale_y, 0.5);
  EXPECT_EQ(plan.input_width, 16);
  EXPECT_EQ(plan.input_height, 10);
}

TEST(PlanInput, PortraitImagesScaleTheirHeightToTheLongSide) {
  const InputPlan plan = plan_input(with_resize(16), 20, 30);
  EXPECT_EQ(plan.resized_width, 10);
  EXPECT_EQ(plan.resized_height, 16);
}

TEST(PlanInput, UpsamplesSmallImagesAndLeavesSquareOnesSquare) {
  const InputPlan plan = plan_input(with_resize(1024), 512, 512);
  EXPECT_EQ(plan.resized_width, 1024);
  EXPECT_EQ(plan.resized_height, 1024);
  EXPECT_DOUBLE_EQ(plan.scale_x, 2.0);
}

TEST(PlanInput, LongSideZeroKeepsTheImageSize) {
  const InputPlan plan = plan_input(with_resize(0), 37, 11);
  EXPECT_EQ(plan.resized_width, 37);
  EXPECT_EQ(plan.resized_height, 11);
  EXPECT_DOUBLE_EQ(plan.scale_x, 1.0);
}

TEST(PlanInput, PadsRightAndBottomToTheStride) {
  const InputPlan plan = plan_input(with_resize(1024, 16), 3000, 2000);
  EXPECT_EQ(plan.resized_width, 1024);
  EXPECT_EQ(plan.resized_height, 682);
  EXPECT_EQ(plan.input_width, 1024);
  EXPECT_EQ(plan.input_height, 688);
}

TEST(PlanInput, FixedTileIsTheInputAndMustHoldTheImage) {
  ModelMetadata m = with_resize(0, 8);
  m.tile_size = std::array<int, 2>{16, 24};
  const InputPlan plan = plan_input(m, 12, 5);
  EXPECT_EQ(plan.input_width, 16);
  EXPECT_EQ(plan.input_height, 24);
  EXPECT_EQ(net_error_from([&] { plan_input(m, 17, 5); }).kind(), NetErrorKind::Input);
}

TEST(PlanInput, RefusesDegenerateImages) {
  EXPECT_EQ(net_error_from([] { plan_input(with_resize(16), 0, 5); }).kind(), NetErrorKind::Usage);
  EXPECT_EQ(net_error_from([] { plan_input(with_resize(16), 10000, 1); }).kind(),
            NetErrorKind::Input);
}

TEST(PlanInput, KeypointsMapBackWithThePixelCentreRule) {
  const InputPlan plan = plan_input(with_resize(16), 30, 20);
  // Resized pixel centre (i, j) -> ((i + 0.5) / s - 0.5, (j + 0.5) / s - 0.5).
  const auto [x, y] = to_full_image(plan, 3, 7);
  EXPECT_DOUBLE_EQ(x, 3.5 * 30.0 / 16.0 - 0.5);
  EXPECT_DOUBLE_EQ(y, 7.5 * 2.0 - 0.5);
  // The resized image's outer edge (-0.5) is the full image's outer edge.
  EXPECT_DOUBLE_EQ(to_full_image(plan, -0.5, -0.5)[0], -0.5);
  EXPECT_DOUBLE_EQ(to_full_image(plan, 15.5, 9.5)[1], 19.5);
}

// ---------------------------------------------------------------------------------------------
// select_keypoints: padding, non-finite values, masks, the cap.

TEST(SelectKeypoints, DropsKeypointsInThePaddingAndNonFiniteOnes) {
  const InputPlan plan = plan_input(with_resize(0, 8), 6, 5);  // input 8x8
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> xy{0, 0, 5, 4, 5.4f, 4.4f, 5.5f, 0, 0, 4.5f, 7, 7, nan, 1, 1, 1};
  const std::vector<float> scores{1, 1, 1, 1, 1, 1, 1, nan};
  EXPECT_EQ(select_keypoints(plan, xy, scores, {}, 0), (std::vector<std::size_t>{0, 1, 2}));
}

TEST(SelectKeypoints, MaskIsLookedUpAtTheFullResolutionPixel) {
  const InputPlan plan = plan_input(with_resize(2), 4, 2);  // scale 0.5: x_full = 2x + 0.5
  std::vector<float> mask(8, 1.f);
  mask[6] = 0.f;  // full pixel (2, 1); every keypoint here has full y = 0.5, in row 1
  const std::vector<float> xy{0, 0, 1, 0, 0.74f, 0};  // full x 0.5, 2.5, 1.98
  const std::vector<float> scores{1, 1, 1};
  // 0.5 rounds to pixel 1 (kept); 2.5 to pixel 3 (kept); 1.98 to pixel 2 (masked).
  EXPECT_EQ(select_keypoints(plan, xy, scores, mask, 0), (std::vector<std::size_t>{0, 1}));
  const std::vector<float> short_mask(3, 1.f);
  EXPECT_EQ(net_error_from([&] { select_keypoints(plan, xy, scores, short_mask, 0); }).kind(),
            NetErrorKind::Usage);
}

TEST(SelectKeypoints, CapKeepsTheStrongestWithEarlierOnesWinningTies) {
  const InputPlan plan = plan_input(with_resize(0), 8, 1);
  const std::vector<float> xy{0, 0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0};
  const std::vector<float> scores{0.5f, 0.9f, 0.5f, 0.1f, 0.9f, 0.5f};
  EXPECT_EQ(select_keypoints(plan, xy, scores, {}, 3), (std::vector<std::size_t>{0, 1, 4}));
  EXPECT_EQ(select_keypoints(plan, xy, scores, {}, 2), (std::vector<std::size_t>{1, 4}));
  EXPECT_EQ(select_keypoints(plan, xy, scores, {}, 0).size(), 6u);
  EXPECT_EQ(select_keypoints(plan, xy, scores, {}, 10).size(), 6u);
}

// ---------------------------------------------------------------------------------------------
// parse_metadata.

TEST(ParseMetadata, MinimalKeypointModelTakesTheDefaults) {
  const ModelMetadata m =
      parse_metadata(R"({"version": 1, "architecture": "disk", "output": "keypoints"})", "m.pt");
  EXPECT_EQ(m.architecture, "disk");
  EXPECT_EQ(m.role, ModelRole::Keypoints);
  EXPECT_EQ(m.device, "any");
  EXPECT_EQ(m.channels, 3);
  EXPECT_EQ(m.long_side, 1024);
  EXPECT_EQ(m.stride, 1);
  EXPECT_EQ(m.padding, Padding::Zero);
  EXPECT_EQ(m.antialias, Antialias::Gaussian);
  EXPECT_FALSE(m.tile_size.has_value());
  EXPECT_EQ(m.value_range[1], 1.f);
  EXPECT_EQ(m.max_keypoints, 0);
}

TEST(ParseMetadata, ReadsEveryField) {
  const ModelMetadata m = parse_metadata(R"({
      "version": 1, "architecture": "disk+lightglue", "output": "keypoints+matches",
      "device": "cuda", "channels": 1, "value_range": [-1, 1], "long_side": 512,
      "antialias": "triangle", "stride": 16, "padding": "replicate", "tile_size": [512, 256],
      "max_keypoints": 2048, "descriptor_dim": 128, "filter_threshold": 0.1,
      "weights": "ignored: unknown fields are kept for people"})",
                                         "m.pt");
  EXPECT_EQ(m.role, ModelRole::Both);
  EXPECT_EQ(m.device, "cuda");
  EXPECT_EQ(m.channels, 1);
  EXPECT_EQ(m.value_range[0], -1.f);
  EXPECT_EQ(m.long_side, 512);
  EXPECT_EQ(m.antialias, Antialias::Triangle);
  EXPECT_EQ(m.stride, 16);
  EXPECT_EQ(m.padding, Padding::Replicate);
  ASSERT_TRUE(m.tile_size.has_value());
  EXPECT_EQ((*m.tile_size)[0], 512);
  EXPECT_EQ((*m.tile_size)[1], 256);
  EXPECT_EQ(m.max_keypoints, 2048);
  EXPECT_EQ(m.descriptor_dim, 128);
  EXPECT_FLOAT_EQ(m.filter_threshold, 0.1f);
}

TEST(ParseMetadata, RefusesWhatItCannotTrustNamingTheField) {
  const std::string base = R"("version": 1, "architecture": "disk", "output": "keypoints")";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"{" + base, "not valid JSON"},
      {"[1, 2]", "JSON object"},
      {R"({"version": 2, "architecture": "disk", "output": "keypoints"})", "\"version\""},
      {R"({"version": 1, "output": "keypoints"})", "\"architecture\""},
      {R"({"version": 1, "architecture": "disk", "output": "features"})", "\"output\""},
      {"{" + base + R"(, "channels": 3.5})", "\"channels\""},
      {"{" + base + R"(, "channels": "three"})", "\"channels\""},
      {"{" + base + R"(, "channels": 4})", "\"channels\""},
      {"{" + base + R"(, "value_range": [1, 1]})", "\"value_range\""},
      {"{" + base + R"(, "value_range": [0]})", "\"value_range\""},
      {"{" + base + R"(, "padding": "mirror"})", "\"padding\""},
      {"{" + base + R"(, "antialias": "lanczos"})", "\"antialias\""},
      {"{" + base + R"(, "device": "tpu"})", "\"device\""},
      {"{" + base + R"(, "stride": 16, "tile_size": [500, 512]})", "\"tile_size\""},
      {"{" + base + R"(, "max_keypoints": -1})", "\"max_keypoints\""},
  };
  for (const auto& [text, field] : cases) {
    const NetError error = net_error_from([&] { parse_metadata(text, "model.pt"); });
    EXPECT_EQ(error.kind(), NetErrorKind::Input) << text;
    EXPECT_NE(std::string(error.what()).find(field), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("model.pt"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace diastereo::match_net
