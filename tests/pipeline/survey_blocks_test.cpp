// Survey blocks (pipeline/survey.hpp): a grid fixed by the left image, so that a ROI's tiles
// take the survey the whole image's run gives the same cells.

#include <gtest/gtest.h>

#include "diastereo/io/raster.hpp"
#include "diastereo/pipeline/survey.hpp"
#include "support/test_support.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;

Plan plan_over(const fs::path& left, const std::vector<Tile>& tiles, const fs::path& out) {
  Plan plan;
  plan.config.images = {{left, {}, "", {}}, {left, {}, "", {}}};
  plan.config.output = out;
  plan.pairs = {{0, 1}};
  for (const Tile& t : tiles)
    plan.units.push_back(
        {int(plan.units.size()), 0, 1, t, "u" + std::to_string(plan.units.size())});
  return plan;
}

TEST(SurveyBlocks, AGridFixedByTheImageNotByTheRoi) {
  test::ScratchDir dir;
  io::write_raster(dir / "big.tif", Image<std::uint8_t>(9000, 300, 1, 1));
  io::write_raster(dir / "small.tif", Image<std::uint8_t>(1000, 800, 1, 1));
  // Tiles whose centres fall in blocks 0, 0, 1 and 2 of a 9000-px-wide image.
  const Plan big =
      plan_over(dir / "big.tif",
                {{0, 0, 512, 300}, {3500, 0, 512, 300}, {3900, 0, 512, 300}, {8500, 0, 500, 300}},
                dir.path() / "out");
  EXPECT_EQ(survey_block(big, big.units[0]).bx, 0);
  EXPECT_EQ(survey_block(big, big.units[1]).bx, 0);  // centre 3756 < 4096
  EXPECT_EQ(survey_block(big, big.units[2]).bx, 1);  // centre 4156
  const SurveyBlock last = survey_block(big, big.units[3]);
  EXPECT_EQ(last.bx, 2);
  EXPECT_EQ(last.region.x, 8192);
  EXPECT_EQ(last.region.width, 9000 - 8192);  // clipped to the image
  EXPECT_FALSE(last.single_block);
  const std::vector<SurveyBlock> blocks = survey_blocks(big);
  ASSERT_EQ(blocks.size(), 3u);
  EXPECT_NE(survey_path(big, blocks[0]), survey_path(big, blocks[1]));
  EXPECT_EQ(survey_path(big, blocks[1]).filename(), "survey_y000000_x004096.json");
  // A ROI's tile and the whole image's tile over the same cells share block and fingerprint.
  const Plan roi = plan_over(dir / "big.tif", {{4300, 20, 300, 200}}, dir.path() / "out");
  EXPECT_EQ(survey_fingerprint(roi, survey_block(roi, roi.units[0])),
            survey_fingerprint(big, blocks[1]));
  // An image within one block: one survey.json for the pair, the whole image.
  const Plan small =
      plan_over(dir / "small.tif", {{0, 0, 500, 400}, {500, 400, 500, 400}}, dir.path() / "out");
  ASSERT_EQ(survey_blocks(small).size(), 1u);
  const SurveyBlock whole = survey_blocks(small)[0];
  EXPECT_TRUE(whole.single_block);
  EXPECT_EQ(survey_path(small, whole).filename(), "survey.json");
  EXPECT_EQ(whole.region.width, 1000);
  EXPECT_EQ(whole.region.height, 800);
}

}  // namespace
}  // namespace diastereo::pipeline
