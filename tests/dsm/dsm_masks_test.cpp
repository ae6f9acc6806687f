// dsm::RasterizeJob::masks (docs/masks.md): areas blanked in the DSM after fusion and hole
// filling, from a lon/lat polygon (transformed into the DSM's UTM grid) and from a raster of the
// DSM grid's size.

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/ply.hpp"
#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {
namespace fs = std::filesystem;
using test::ScratchDir;

const io::Provenance kProvenance{"rasterize-dsm", "test", "rasterize-dsm test", ""};
constexpr double kX0 = 500000, kY0 = 4000000;  // UTM 31N

// A point at the centre of every cell of a 20 × 20 grid of 1 m from (kX0, kY0), height = col.
void write_full_cloud(const fs::path& path) {
  io::PlyCloud cloud;
  cloud.epsg = 32631;
  for (int row = 0; row < 20; ++row)
    for (int col = 0; col < 20; ++col)
      cloud.xyz.insert(cloud.xyz.end(), {kX0 + col + 0.5, kY0 - row - 0.5, double(col)});
  io::write_ply(path, cloud);
}

RasterizeJob job_for(const ScratchDir& dir) {
  RasterizeJob job;
  job.groups = {{dir / "a.ply"}};
  job.output = dir / "dsm.tif";
  job.resolution = 1;
  job.bounds = Bounds{kX0, kY0 - 20, kX0 + 20, kY0};
  return job;
}

TEST(DsmMasks, LonLatPolygonBlanksTheCellsWhoseCentreIsInside) {
  ScratchDir dir;
  write_full_cloud(dir / "a.ply");
  // The UTM square [kX0 + 5, kX0 + 10] × [kY0 − 8, kY0 − 4] in lon/lat: 5 × 4 cells.
  const io::CrsTransform utm("EPSG:32631", "EPSG:4326");
  std::string ring;
  for (auto [e, n] : std::vector<std::array<double, 2>>{{kX0 + 5, kY0 - 8},
                                                        {kX0 + 10, kY0 - 8},
                                                        {kX0 + 10, kY0 - 4},
                                                        {kX0 + 5, kY0 - 4},
                                                        {kX0 + 5, kY0 - 8}}) {
    ASSERT_TRUE(utm.forward(e, n));
    char vertex[80];
    std::snprintf(vertex, sizeof vertex, "%s[%.10f, %.10f]", ring.empty() ? "" : ", ", e, n);
    ring += vertex;
  }
  test::write_text(dir / "water.geojson",
                   R"({"type": "Polygon", "coordinates": [[)" + ring + "]]}");
  RasterizeJob job = job_for(dir);
  job.masks = {{dir / "water.geojson", 0, std::nullopt}};
  const nlohmann::json doc = run_rasterize_dsm(job, kProvenance);
  EXPECT_EQ(doc["counts"]["masked_cells"], 20);
  EXPECT_EQ(doc["params"]["masks"][0]["file"], (dir / "water.geojson").string());
  const ImageF dsm = io::read_raster(dir / "dsm.tif");
  int blank = 0;
  for (int row = 0; row < 20; ++row)
    for (int col = 0; col < 20; ++col) {
      const bool in = col >= 5 && col < 10 && row >= 4 && row < 8;
      blank += std::isnan(dsm(col, row));
      if (!in) {
        EXPECT_EQ(dsm(col, row), float(col)) << col << ", " << row;
      }
    }
  EXPECT_EQ(blank, 20);

  // Grown by one cell: a 7 × 6 block less its four corners (a disc, not a square).
  job.masks[0].grow_px = 1;
  EXPECT_EQ(run_rasterize_dsm(job, kProvenance)["counts"]["masked_cells"], 7 * 6 - 4);
}

TEST(DsmMasks, RasterOfTheGridsSizeOrRefused) {
  ScratchDir dir;
  write_full_cloud(dir / "a.ply");
  ImageU8 m(20, 20, 1, 0);
  m(3, 2) = 1, m(4, 2) = 7;
  io::write_raster(dir / "m.tif", m);
  RasterizeJob job = job_for(dir);
  job.masks = {{dir / "m.tif", 0, std::nullopt}};
  EXPECT_EQ(run_rasterize_dsm(job, kProvenance)["counts"]["masked_cells"], 2);
  const ImageF dsm = io::read_raster(dir / "dsm.tif");
  EXPECT_TRUE(std::isnan(dsm(3, 2)) && std::isnan(dsm(4, 2)) && dsm(5, 2) == 5.0f);

  io::write_raster(dir / "small.tif", ImageU8(10, 10, 1, 1));
  job.masks = {{dir / "small.tif", 0, std::nullopt}};
  fs::remove(dir / "dsm.tif");
  const Error e = test::error_from([&] { run_rasterize_dsm(job, kProvenance); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(e.what()).find("small.tif"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace diastereo::dsm
