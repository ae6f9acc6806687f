// rasterize-dsm run as a user runs it: clouds written with io::write_ply, the DSM, count raster,
// quicklook and sidecar it writes, pairs given as comma groups and fused, and its exit codes
// (2 usage, 3 bad input) with nothing written on failure.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/ply.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {
namespace fs = std::filesystem;

constexpr double kX0 = 355000, kY0 = 7650000;  // UTM 40S (Réunion)

// Points at the centres of cells (col, row) of the 0.5 m grid with top-left corner (kX0, kY0).
void write_cloud(const fs::path& path, const std::vector<std::array<double, 3>>& col_row_z,
                 int epsg = 32740) {
  io::PlyCloud cloud;
  cloud.epsg = epsg;
  for (const auto& [col, row, z] : col_row_z) {
    cloud.xyz.insert(cloud.xyz.end(), {kX0 + 0.5 * col + 0.25, kY0 - 0.5 * row - 0.25, z});
    cloud.rgb.insert(cloud.rgb.end(), {100, 100, 100});
  }
  io::write_ply(path, cloud);
}

TEST(RasterizeDsmTool, WritesDsmCountQuicklookAndSidecar) {
  ScratchDir dir;
  std::vector<std::array<double, 3>> points;
  for (int row = 0; row < 40; ++row)
    for (int col = 0; col < 60; ++col)
      if (col != 30 || row != 20)
        points.push_back({double(col), double(row), 10.0 + (col >= 40 ? 8 : 0)});
  points.push_back({5, 5, 50});  // a higher point in the same cell wins (max)
  write_cloud(dir / "cloud.ply", points);
  const CommandResult run =
      run_tool("rasterize-dsm",
               shell_quoted(dir / "cloud.ply") + " -o " + shell_quoted(dir / "out" / "dsm.tif") +
                   " --count " + shell_quoted(dir / "out" / "count.tif") + " --quicklook " +
                   shell_quoted(dir / "out" / "dsm.png") + " --of COG --quiet --fill-holes 4");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  const io::RasterInfo info = io::raster_info(dir / "out" / "dsm.tif", {"IMAGE_STRUCTURE"});
  EXPECT_EQ(info.epsg, 32740);
  EXPECT_EQ(*info.geotransform, (std::array<double, 6>{kX0, 0.5, 0, kY0, 0, -0.5}));
  EXPECT_EQ(info.metadata.at("IMAGE_STRUCTURE").at("LAYOUT"), "COG");
  const ImageF dsm = io::read_raster(dir / "out" / "dsm.tif");
  EXPECT_EQ(dsm(5, 5), 50.f);
  EXPECT_EQ(dsm(0, 0), 10.f);
  EXPECT_EQ(dsm(45, 3), 18.f);
  EXPECT_NEAR(dsm(30, 20), 10.f, 1e-4);  // the 1-cell hole, filled from its rim
  const auto counts = io::read_raster_as<std::uint32_t>(dir / "out" / "count.tif");
  EXPECT_EQ(counts(5, 5), 2u);
  EXPECT_EQ(counts(30, 20), 0u);
  EXPECT_EQ(io::raster_info(dir / "out" / "dsm.png").band_count(), 3);
  const nlohmann::json doc = io::read_sidecar(dir / "out" / "dsm.json", "dsm");
  EXPECT_EQ(doc["inputs"]["clouds"][0], "../cloud.ply");
  EXPECT_EQ(doc["counts"]["hole_cells_filled"], 1);
  EXPECT_EQ(doc["files"]["quicklook"], "dsm.png");
  EXPECT_EQ(doc["params"]["aggregation"], "max");
}

TEST(RasterizeDsmTool, CommaGroupsArePairsFusedByTheMedian) {
  ScratchDir dir;
  write_cloud(dir / "a1.ply", {{0, 0, 1}});
  write_cloud(dir / "a2.ply", {{1, 0, 4}});
  write_cloud(dir / "b.ply", {{0, 0, 3}, {1, 0, 6}});
  write_cloud(dir / "c.ply", {{0, 0, 20}, {1, 0, 5}});
  const CommandResult run = run_tool(
      "rasterize-dsm", shell_quoted(dir / "a1.ply") + "," + shell_quoted(dir / "a2.ply") + " " +
                           shell_quoted(dir / "b.ply") + " " + shell_quoted(dir / "c.ply") +
                           " -o " + shell_quoted(dir / "dsm.tif") + " --fuse median --bounds " +
                           std::to_string(kX0) + " " + std::to_string(kY0 - 0.5) + " " +
                           std::to_string(kX0 + 1) + " " + std::to_string(kY0));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const ImageF dsm = io::read_raster(dir / "dsm.tif");
  ASSERT_EQ(dsm.width(), 2);
  ASSERT_EQ(dsm.height(), 1);
  EXPECT_EQ(dsm(0, 0), 3.f);
  EXPECT_EQ(dsm(1, 0), 5.f);
  EXPECT_EQ(io::read_sidecar(dir / "dsm.json", "dsm")["pairs"], 3);
}

TEST(RasterizeDsmTool, BadInputExitsWith3AndWritesNothing) {
  ScratchDir dir;
  write_cloud(dir / "nocrs.ply", {{0, 0, 1}}, 0);
  CommandResult run = run_tool(
      "rasterize-dsm", shell_quoted(dir / "nocrs.ply") + " -o " + shell_quoted(dir / "dsm.tif"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("--crs"), std::string::npos) << run.err;
  run = run_tool("rasterize-dsm", shell_quoted(dir / "nocrs.ply") + " -o " +
                                      shell_quoted(dir / "dsm.tif") + " --crs EPSG:32740 --quiet");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  fs::remove(dir / "dsm.tif"), fs::remove(dir / "dsm.json");

  write_cloud(dir / "nan.ply", {{std::nan(""), 0, 1}});
  run = run_tool("rasterize-dsm",
                 shell_quoted(dir / "nan.ply") + " -o " + shell_quoted(dir / "dsm.tif"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  write_cloud(dir / "bad_epsg.ply", {{0, 0, 1}}, 123456);
  run = run_tool("rasterize-dsm",
                 shell_quoted(dir / "bad_epsg.ply") + " -o " + shell_quoted(dir / "dsm.tif"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("EPSG:123456"), std::string::npos) << run.err;
  test::write_text(dir / "cut.ply",
                   "ply\nformat binary_little_endian 1.0\nelement vertex 5\n"
                   "property double x\nproperty double y\nproperty double z\n"
                   "end_header\n1234");
  run = run_tool("rasterize-dsm",
                 shell_quoted(dir / "cut.ply") + " -o " + shell_quoted(dir / "dsm.tif"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("truncated"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir / "dsm.tif"));
  EXPECT_FALSE(fs::exists(dir / "dsm.json"));
}

TEST(RasterizeDsmTool, UsageErrorsExitWith2) {
  ScratchDir dir;
  write_cloud(dir / "a.ply", {{0, 0, 1}});
  const std::string base =
      shell_quoted(dir / "a.ply") + " -o " + shell_quoted(dir / "dsm.tif") + " ";
  for (const std::string& options : std::vector<std::string>{
           std::string("--aggregation average"), "--crs UTM", "--sigma -1", "--radius -2",
           "--bounds 1 2 3", "--fuse mean",
           "--bounds 0 0 1 1 --like " + shell_quoted(dir / "a.ply"), "--resolution 0"}) {
    const CommandResult run = run_tool("rasterize-dsm", base + options);
    EXPECT_EQ(run.exit_code, 2) << options << ": " << run.err;
  }
  EXPECT_FALSE(fs::exists(dir / "dsm.tif"));
}

}  // namespace
}  // namespace diastereo::test
