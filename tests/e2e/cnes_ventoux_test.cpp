// The CNES Ventoux pair as CNES tools ship it (../shared/data/cnes_ventoux): two crops whose
// geotransforms are pixel offsets into their products, each with the product's RPC as an OSSIM
// keyword list beside it. rpc-info and diastereo take them as they are (docs/rpc-info.md,
// "OSSIM .geom and CNES crops").

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;

TEST(CnesVentoux, RpcInfoReadsTheCropWithTheGeomBesideIt) {
  DIASTEREO_REQUIRE_DATA(left, "cnes_ventoux/left_image.tif");
  const CommandResult r = run_tool("rpc-info", shell_quoted(left));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("OSSIM keyword list"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pixel offset (5000.0, 5000.0)"), std::string::npos) << r.out;
  const CommandResult json = run_tool("rpc-info", shell_quoted(left) + " --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json doc = nlohmann::json::parse(json.out);
  EXPECT_EQ(doc["crop_offset"]["x"], 5000.0);
  EXPECT_EQ(doc["image_size"], nlohmann::json({500, 500}));

  ScratchDir dir;
  write_text(dir / "grid.geom", "type:  ossimCoarseGridModel\n");
  const CommandResult grid = run_tool("rpc-info", shell_quoted(dir / "grid.geom"));
  EXPECT_EQ(grid.exit_code, 3) << grid.err;
  EXPECT_NE(grid.err.find("ossimCoarseGridModel"), std::string::npos) << grid.err;
}

// The DSM of one order against the other's on their common cells.
double median_difference(const fs::path& a_path, const fs::path& b_path, long* common) {
  const ImageF a = io::read_raster(a_path), b = io::read_raster(b_path);
  const auto ga = *io::raster_info(a_path).geotransform, gb = *io::raster_info(b_path).geotransform;
  const int dx = int(std::lround((gb[0] - ga[0]) / ga[1]));
  const int dy = int(std::lround((gb[3] - ga[3]) / ga[5]));
  std::vector<double> d;
  for (int y = 0; y < b.height(); ++y)
    for (int x = 0; x < b.width(); ++x) {
      const int xa = x + dx, ya = y + dy;
      if (xa < 0 || ya < 0 || xa >= a.width() || ya >= a.height()) continue;
      if (std::isfinite(a(xa, ya)) && std::isfinite(b(x, y))) d.push_back(a(xa, ya) - b(x, y));
    }
  *common = static_cast<long>(d.size());
  if (d.empty()) return NAN;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

// `diastereo run` on the pair in the order given, with `config` for the rest; its DSM.
fs::path run_pair(const fs::path& dir, const fs::path& first, const fs::path& second,
                  const std::string& name, nlohmann::json config) {
  config["images"] = {first.string(), second.string()};
  config["output"] = (dir / name).string();
  write_text(dir / (name + ".json"), config.dump());
  const CommandResult r =
      run_tool("diastereo", "run " + shell_quoted(dir / (name + ".json")) + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / name / "dsm.tif";
}

// End to end from the .tif + .geom as they are, with nothing but the two images in the config.
// The two products' RPCs disagree by ~4.8 px across the epipolar lines: the rectification's
// vertical correction takes it out of the matching and the triangulation out of the right ray
// (s2p's convention; before, all points were 4.8 px off their curves and the run failed). The
// two orders' DSMs differ by what moving the other image's ray moves (measured: median 0.32 m);
// a bundle adjustment (2.4 px RMS before, 0.1 px after) takes the disagreement out of both. The
// DIMAP file of the left product gives the DSM of its .geom bit for bit.
TEST(CnesVentoux, PairRunsEndToEndInEitherOrder) {
  DIASTEREO_REQUIRE_DATA(left, "cnes_ventoux/left_image.tif");
  DIASTEREO_REQUIRE_DATA(right, "cnes_ventoux/right_image.tif");
  DIASTEREO_REQUIRE_DATA(dimap, "cnes_ventoux/RPC_PHR1B_P_201308051042194_SEN_690908101-001.XML");
  ScratchDir dir;
  const fs::path forward = run_pair(dir.path(), left, right, "forward", {});
  const fs::path backward = run_pair(dir.path(), right, left, "backward", {});
  ASSERT_TRUE(fs::exists(forward) && fs::exists(backward));
  long common = 0;
  EXPECT_LT(std::abs(median_difference(forward, backward, &common)), 0.5);
  EXPECT_GT(common, 40000);

  nlohmann::json with_dimap = {
      {"images", {{{"image", left.string()}, {"rpc", dimap.string()}}, right.string()}},
      {"output", (dir / "dimap").string()}};
  write_text(dir / "dimap.json", with_dimap.dump());
  const CommandResult r =
      run_tool("diastereo", "run " + shell_quoted(dir / "dimap.json") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_text(dir / "dimap" / "dsm.tif").size(), read_text(forward).size());
  EXPECT_EQ(median_difference(forward, dir / "dimap" / "dsm.tif", &common), 0.0);
  const ImageF a = io::read_raster(forward), b = io::read_raster(dir / "dimap" / "dsm.tif");
  ASSERT_EQ(a.size(), b.size());
  long different = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    different +=
        !(a.data()[i] == b.data()[i] || (std::isnan(a.data()[i]) && std::isnan(b.data()[i])));
  EXPECT_EQ(different, 0);

  const fs::path adjusted =
      run_pair(dir.path(), left, right, "adjusted", {{"bundle_adjust", true}});
  EXPECT_LT(std::abs(median_difference(forward, adjusted, &common)), 0.1);
  const nlohmann::json log = nlohmann::json::parse(read_text(dir / "adjusted" / "run.json"));
  EXPECT_LT(log["bundle_adjustment"]["rms_after_px"].get<double>(), 0.3);
}

// With the SRTM tile as DEM (the default then: bundle adjustment with the DEM as height gauge),
// the crops' DSMs cover 4 or 5 of its 90-m cells: too few for the merge's DSM-onto-DEM offset,
// whose value was the terrain's luck (−5.1 m in one order, −2.4 m in the other: the two DSMs
// were 3.0 m apart). It is skipped with its reason, and the orders agree within 0.5 m (measured:
// median 0.29 m, from the adjustment's gauge).
TEST(CnesVentoux, ADemOfFewCellsUnderTheDsmMovesNoOrder) {
  DIASTEREO_REQUIRE_DATA(left, "cnes_ventoux/left_image.tif");
  DIASTEREO_REQUIRE_DATA(right, "cnes_ventoux/right_image.tif");
  DIASTEREO_REQUIRE_DATA(dem, "cnes_ventoux/N44E005.hgt");
  ScratchDir dir;
  const nlohmann::json config = {{"dem", dem.string()}, {"dem_vertical", "egm96"}};
  const fs::path forward = run_pair(dir.path(), left, right, "forward", config);
  const fs::path backward = run_pair(dir.path(), right, left, "backward", config);
  ASSERT_TRUE(fs::exists(forward) && fs::exists(backward));
  long common = 0;
  EXPECT_LT(std::abs(median_difference(forward, backward, &common)), 0.5);
  EXPECT_GT(common, 40000);
  const nlohmann::json log = nlohmann::json::parse(read_text(dir / "forward" / "run.json"));
  const nlohmann::json& merge = log["absolute_height"]["pairs"][0]["merge"];
  EXPECT_TRUE(merge.contains("skipped")) << merge;
  EXPECT_EQ(merge["offset_removed_m"], 0.0);
}

// The biased right model (line_off moved by 60 lines) is beyond what the tie-point search
// reaches: the adjustment, on by default with a DEM, is skipped with its reason in run.json. The
// pair runs (the vertical part of the error is taken out), but its heights lie ~83 m off the
// DEM, and the crops cover too few SRTM cells for the merge to anchor them: the run says so and
// exits 5, rather than writing an 83-m-off DSM with exit 0 (or stopping on an internal error).
TEST(CnesVentoux, ASkippedAdjustmentIsReported) {
  DIASTEREO_REQUIRE_DATA(left, "cnes_ventoux/left_image.tif");
  DIASTEREO_REQUIRE_DATA(right, "cnes_ventoux/right_image.tif");
  DIASTEREO_REQUIRE_DATA(biased, "cnes_ventoux/right_image_bias.geom");
  DIASTEREO_REQUIRE_DATA(dem, "cnes_ventoux/N44E005.hgt");
  ScratchDir dir;
  const nlohmann::json config = {
      {"images",
       {{{"image", left.string()}}, {{"image", right.string()}, {"rpc", biased.string()}}}},
      {"dem", dem.string()},
      {"dem_vertical", "egm96"},
      {"output", (dir / "out").string()}};
  write_text(dir / "run.json", config.dump());
  const CommandResult r =
      run_tool("diastereo", "run " + shell_quoted(dir / "run.json") + " --quiet");
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_EQ(r.err.find("json.exception"), std::string::npos) << r.err;
  const nlohmann::json log = nlohmann::json::parse(read_text(dir / "out" / "run.json"));
  EXPECT_TRUE(log["bundle_adjustment"].contains("skipped")) << log["bundle_adjustment"];
  EXPECT_NE(r.err.find("m from the DEM"), std::string::npos) << r.err;
  ASSERT_EQ(log["absolute_height"]["failures"].size(), 1u) << log["absolute_height"];
}

}  // namespace
}  // namespace diastereo::test
