// run_rasterize_dsm end to end in the library: exact DSMs from hand-made clouds, the GeoTIFF's CRS,
// geotransform and nodata read back with GDAL, --like with clouds in another CRS, sidecar
// inputs, fusion, and the refusals (no CRS, unknown EPSG, nothing in the grid, memory).

#include "diastereo/dsm/rasterize_dsm.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/ply.hpp"
#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {
namespace fs = std::filesystem;
using test::error_from;
using test::ScratchDir;
using test::contains;

const io::Provenance kProvenance{"rasterize-dsm", "test", "rasterize-dsm test", ""};
constexpr double kX0 = 500000, kY0 = 4000000;  // UTM 31N, near 36°N 3°E


// Points at the centres of cells (col, row) of the 1 m grid with top-left corner (kX0, kY0).
io::PlyCloud cloud_at(const std::vector<std::array<double, 3>>& col_row_z, int epsg = 32631) {
  io::PlyCloud cloud;
  cloud.epsg = epsg;
  for (const auto& [col, row, z] : col_row_z)
    cloud.xyz.insert(cloud.xyz.end(), {kX0 + col + 0.5, kY0 - row - 0.5, z});
  return cloud;
}

RasterizeJob job_for(const ScratchDir& dir, std::vector<std::vector<fs::path>> groups) {
  RasterizeJob job;
  job.groups = std::move(groups);
  job.output = dir / "dsm.tif";
  job.resolution = 1;
  return job;
}

TEST(RasterizeDsm, WritesTheExactDsmWithCrsGeotransformAndSidecar) {
  ScratchDir dir;
  io::write_ply(dir / "a.ply", cloud_at({{0, 0, 10}, {0, 0, 12}, {2, 1, 5}, {1, 1, 7}}));
  RasterizeJob job = job_for(dir, {{dir / "a.ply"}});
  job.count = dir / "count.tif";
  const nlohmann::json doc = run_rasterize_dsm(job, kProvenance);

  const io::RasterInfo info = io::raster_info(dir / "dsm.tif");
  EXPECT_EQ(info.epsg, 32631);
  ASSERT_TRUE(info.geotransform);
  // s2p's rule on x ∈ [kX0+0.5, kX0+2.5], y ∈ [kY0−1.5, kY0−0.5].
  EXPECT_EQ(*info.geotransform, (std::array<double, 6>{kX0, 1, 0, kY0, 0, -1}));
  EXPECT_EQ(info.width, 3);
  EXPECT_EQ(info.height, 3);  // 1 − ⌊(ymin − kY0)/1⌋: s2p's rule keeps a spare row
  ASSERT_EQ(info.bands[0].type, io::PixelType::Float32);
  ASSERT_TRUE(info.bands[0].nodata);
  EXPECT_TRUE(std::isnan(*info.bands[0].nodata));
  const ImageF dsm = io::read_raster(dir / "dsm.tif");
  EXPECT_EQ(dsm(0, 0), 12.f);
  EXPECT_TRUE(std::isnan(dsm(1, 0)));
  EXPECT_EQ(dsm(1, 1), 7.f);
  EXPECT_EQ(dsm(2, 1), 5.f);
  const auto counts = io::read_raster_as<std::uint32_t>(dir / "count.tif");
  EXPECT_EQ(counts.values(), (std::vector<std::uint32_t>{2, 0, 0, 0, 1, 1, 0, 0, 0}));

  const nlohmann::json back = io::read_sidecar(dir / "dsm.json", kDsmKind);
  EXPECT_EQ(back, doc);
  EXPECT_EQ(back["epsg"], 32631);
  EXPECT_EQ(back["aggregation"], "max");
  EXPECT_EQ(back["inputs"]["clouds"][0], "a.ply");
  EXPECT_EQ(back["counts"]["points_in_grid"], 4);
  EXPECT_EQ(back["counts"]["cells_with_data"], 3);
  EXPECT_EQ(back["grid"]["size"], (nlohmann::json{3, 3}));
  EXPECT_EQ(back["files"]["count"], "count.tif");
}

TEST(RasterizeDsm, LikeGridWithCloudsInAnotherCrsAndFromASidecar) {
  ScratchDir dir;
  io::WriteOptions gt;
  gt.geotransform = std::array<double, 6>{kX0, 1, 0, kY0, 0, -1};
  gt.crs = "EPSG:32631";
  io::write_raster(dir / "gt.tif", ImageF(4, 3, 1, 0.f), gt);
  // The same cell centres, in lon/lat (EPSG:4326) and in UTM.
  io::PlyCloud lonlat = cloud_at({{3, 2, 30}, {0, 1, 10}}, 4326);
  const io::CrsTransform utm("EPSG:32631", "EPSG:4326");
  for (std::size_t i = 0; i < lonlat.size(); ++i)
    ASSERT_TRUE(utm.forward(lonlat.xyz[3 * i], lonlat.xyz[3 * i + 1]));
  io::write_ply(dir / "lonlat.ply", lonlat);
  io::write_ply(dir / "utm.ply", cloud_at({{1, 0, 20}, {7, 0, 99}}));  // the second is outside
  test::write_text(
      dir / "utm.json",
      R"({"schema": "diastereo.pointcloud", "schema_version": 1, "cloud": "utm.ply"})");
  RasterizeJob job = job_for(dir, {{dir / "lonlat.ply", dir / "utm.json"}});
  job.like = dir / "gt.tif";
  job.resolution = 0.25;  // ignored: the --like grid decides
  const nlohmann::json doc = run_rasterize_dsm(job, kProvenance);
  const io::RasterInfo info = io::raster_info(dir / "dsm.tif");
  EXPECT_EQ(*info.geotransform, *gt.geotransform);
  EXPECT_EQ(info.epsg, 32631);
  const ImageF dsm = io::read_raster(dir / "dsm.tif");
  EXPECT_EQ(dsm(3, 2), 30.f);
  EXPECT_EQ(dsm(0, 1), 10.f);
  EXPECT_EQ(dsm(1, 0), 20.f);
  EXPECT_EQ(doc["sources"][0]["transformed"], true);
  EXPECT_EQ(doc["sources"][1]["ply"], "utm.ply");
  EXPECT_EQ(doc["sources"][1]["points_outside"], 1);

  job.t_srs_epsg = 32632;
  EXPECT_EQ(error_from([&] { run_rasterize_dsm(job, kProvenance); }).kind(), ErrorKind::Usage);
}

TEST(RasterizeDsm, FusesPairsByTheMedianOfTheirDsms) {
  ScratchDir dir;
  io::write_ply(dir / "p1.ply", cloud_at({{0, 0, 1}, {1, 0, 3}}));
  io::write_ply(dir / "p2a.ply", cloud_at({{0, 0, 2}}));
  io::write_ply(dir / "p2b.ply", cloud_at({{0, 0, 8}, {1, 0, 5}}));  // tile 2 of pair 2
  io::write_ply(dir / "p3.ply", cloud_at({{0, 0, 10}}));
  RasterizeJob job =
      job_for(dir, {{dir / "p1.ply"}, {dir / "p2a.ply", dir / "p2b.ply"}, {dir / "p3.ply"}});
  job.fusion.method = Fusion::Median;
  job.fusion.register_heights = false;
  job.count = dir / "count.tif";
  const nlohmann::json doc = run_rasterize_dsm(job, kProvenance);
  const ImageF dsm = io::read_raster(dir / "dsm.tif");
  EXPECT_EQ(dsm(0, 0), 8.f);  // pair DSMs (max): 1, 8, 10
  EXPECT_EQ(dsm(1, 0), 4.f);  // 3 and 5
  EXPECT_EQ(doc["pairs"], 3);
  EXPECT_EQ(doc["sources"][2]["group"], 1);
  EXPECT_EQ(io::read_raster_as<std::uint32_t>(dir / "count.tif").values(),
            (std::vector<std::uint32_t>{4, 2, 0, 0}));
  job.fusion.method = Fusion::None;  // one raster of every point instead
  run_rasterize_dsm(job, kProvenance);
  EXPECT_EQ(io::read_raster(dir / "dsm.tif")(0, 0), 10.f);
}

TEST(RasterizeDsm, BoundsGiveTheGridAndMeanAggregates) {
  ScratchDir dir;
  io::write_ply(dir / "a.ply", cloud_at({{0, 0, 10}, {0, 0, 12}}));
  RasterizeJob job = job_for(dir, {{dir / "a.ply"}});
  job.bounds = Bounds{kX0 - 1.2, kY0 - 2.5, kX0 + 2, kY0 + 0.3};
  job.accumulate.aggregation = Aggregation::Mean;
  job.raster_format.format = "COG";
  run_rasterize_dsm(job, kProvenance);
  const io::RasterInfo info = io::raster_info(dir / "dsm.tif", {"IMAGE_STRUCTURE"});
  EXPECT_EQ(*info.geotransform, (std::array<double, 6>{kX0 - 2, 1, 0, kY0 + 1, 0, -1}));
  EXPECT_EQ(info.width, 4);
  EXPECT_EQ(info.height, 4);
  EXPECT_EQ(info.metadata.at("IMAGE_STRUCTURE").at("LAYOUT"), "COG");
  EXPECT_EQ(io::read_raster(dir / "dsm.tif")(2, 1), 11.f);
}

TEST(RasterizeDsm, CloudWithoutCrsNeedsTheCrsOption) {
  ScratchDir dir;
  io::write_ply(dir / "a.ply", cloud_at({{0, 0, 10}}, 0));
  RasterizeJob job = job_for(dir, {{dir / "a.ply"}});
  const Error error = error_from([&] { run_rasterize_dsm(job, kProvenance); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_TRUE(contains(error.what(), "a.ply")) << error.what();
  EXPECT_TRUE(contains(error.what(), "--crs")) << error.what();
  EXPECT_FALSE(fs::exists(dir / "dsm.tif"));
  job.crs_epsg = 32631;
  EXPECT_EQ(run_rasterize_dsm(job, kProvenance)["sources"][0]["crs_from_option"], true);
  EXPECT_EQ(io::raster_info(dir / "dsm.tif").epsg, 32631);
}

TEST(RasterizeDsm, UnknownEpsgIsAnInputError) {
  ScratchDir dir;
  io::write_ply(dir / "a.ply", cloud_at({{0, 0, 10}}, 999999));
  const Error error =
      error_from([&] { run_rasterize_dsm(job_for(dir, {{dir / "a.ply"}}), kProvenance); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_TRUE(contains(error.what(), "EPSG:999999")) << error.what();
  EXPECT_FALSE(fs::exists(dir / "dsm.tif"));
}

TEST(RasterizeDsm, NothingToRasterizeIsAnErrorAndWritesNothing) {
  ScratchDir dir;
  io::PlyCloud nan_cloud = cloud_at({{0, 0, 10}, {1, 1, 3}});
  for (double& v : nan_cloud.xyz) v = std::nan("");
  io::write_ply(dir / "nan.ply", nan_cloud);
  io::write_ply(dir / "empty.ply", cloud_at({}));
  for (const char* name : {"nan.ply", "empty.ply"}) {
    const Error error =
        error_from([&] { run_rasterize_dsm(job_for(dir, {{dir / name}}), kProvenance); });
    EXPECT_EQ(error.kind(), ErrorKind::Input) << name;
    EXPECT_TRUE(contains(error.what(), "no DSM written")) << error.what();
  }
  io::write_ply(dir / "far.ply", cloud_at({{100, 100, 3}}));
  RasterizeJob job = job_for(dir, {{dir / "far.ply"}});
  job.bounds = Bounds{kX0, kY0 - 10, kX0 + 10, kY0};
  const Error outside = error_from([&] { run_rasterize_dsm(job, kProvenance); });
  EXPECT_EQ(outside.kind(), ErrorKind::Input);
  EXPECT_TRUE(contains(outside.what(), "inside the DSM grid")) << outside.what();
  EXPECT_FALSE(fs::exists(dir / "dsm.tif"));
  EXPECT_FALSE(fs::exists(dir / "dsm.json"));
}

TEST(RasterizeDsm, MemoryBudgetIsCheckedBeforeRasterizing) {
  ScratchDir dir;
  io::write_ply(dir / "a.ply", cloud_at({{0, 0, 10}}));
  RasterizeJob job = job_for(dir, {{dir / "a.ply"}});
  job.bounds = Bounds{0, 0, 20000, 20000};
  job.memory_limit_mb = 100;
  const Error error = error_from([&] { run_rasterize_dsm(job, kProvenance); });
  EXPECT_EQ(error.kind(), ErrorKind::Resource);
  EXPECT_TRUE(contains(error.what(), "memory_limit_mb")) << error.what();
}

}  // namespace
}  // namespace diastereo::dsm
