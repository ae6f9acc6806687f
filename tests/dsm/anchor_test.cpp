// A DSM's offset to a reference DEM, compared area for area (dsm/anchor.hpp).

#include "diastereo/dsm/anchor.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {

// A 240 × 240 m town at 0.5 m (UTM 31N): a slope with 10 m buildings over a third of the
// ground, and the 30 m DEM of its cell means, 1.5 m lower.
struct Town {
  Grid grid;
  ImageF dsm;
  std::filesystem::path dem;
};

Town make_town(const std::filesystem::path& dir) {
  Town t;
  t.grid = {500000, 5400000, 0.5, 0.5, 480, 480, 32631, ""};
  t.dsm = ImageF(480, 480);
  for (int r = 0; r < 480; ++r)
    for (int c = 0; c < 480; ++c)
      t.dsm(c, r) =
          static_cast<float>(100 + 0.02 * c + ((c / 20) % 3 == 0 && (r / 20) % 2 ? 10 : 0));
  ImageF dem(8, 8);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      double sum = 0;
      for (int r = j * 60; r < (j + 1) * 60; ++r)
        for (int c = i * 60; c < (i + 1) * 60; ++c) sum += t.dsm(c, r);
      dem(i, j) = static_cast<float>(sum / 3600 - 1.5);
    }
  io::WriteOptions o;
  o.geotransform = std::array<double, 6>{500000, 30, 0, 5400000, 0, -30};
  o.crs = "EPSG:32631";
  t.dem = dir / "dem30.tif";
  io::write_raster(t.dem, dem, o);
  return t;
}

TEST(DemCells, TheOffsetOfCellMeansIsFoundExactly) {
  test::ScratchDir dir;
  Town t = make_town(dir.path());
  const io::ReferenceDem dem = dem_over_grid({t.dem, "ellipsoid"}, t.grid);
  const DemCells cells(t.grid, dem);
  const DemOffset o = cells.offset_of(t.dsm);
  EXPECT_EQ(o.cells, 64u);
  EXPECT_NEAR(o.offset_m, 1.5, 1e-3);
  EXPECT_LT(o.mad_m, 1e-3);
  // The median of point differences against the interpolated DEM is pulled by the buildings:
  // what comparing cell means avoids (the street cells sit below their cell's mean).
  std::vector<double> points;
  const io::CrsTransform to_lonlat("EPSG:32631", "EPSG:4326");
  for (int r = 5; r < 480; r += 10)
    for (int c = 5; c < 480; c += 10) {
      const Point2 p = t.grid.cell_centre(c, r);
      double lon = p.x, lat = p.y;
      to_lonlat.forward(lon, lat);
      if (const auto h = dem.height(lon, lat)) points.push_back(t.dsm(c, r) - *h);
    }
  std::sort(points.begin(), points.end());
  EXPECT_LT(points[points.size() / 2], 1.0);  // biased by more than half a metre
  // A DEM cell less than half covered by the DSM is not compared; the others still are.
  for (int r = 0; r < 60; ++r)
    for (int c = 0; c < 40; ++c) t.dsm(c, r) = NAN;
  t.dsm(100, 100) += 50;  // a blunder moves its cell's mean, not the median over cells
  const DemOffset holed = cells.offset_of(t.dsm);
  EXPECT_EQ(holed.cells, 63u);
  EXPECT_NEAR(holed.offset_m, 1.5, 1e-3);
}

}  // namespace
}  // namespace diastereo::dsm
