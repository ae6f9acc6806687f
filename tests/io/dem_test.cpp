// The reference DEM: datums (EGM96 through Debian's proj-data grid, a compound CRS, a grid
// file), bilinear sampling in any CRS, coverage, and the refusals of bad input.

#include "diastereo/io/dem.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::io {
namespace {

namespace fs = std::filesystem;

// A lon/lat DEM of `value` m over [lon0, lon0 + 0.1] × [lat0, lat0 + 0.1], 0.001° cells.
fs::path flat_dem(const fs::path& dir, const std::string& name, float value, double lon0,
                  double lat0, const std::string& crs = "EPSG:4326") {
  WriteOptions o;
  o.geotransform = std::array<double, 6>{lon0, 0.001, 0, lat0 + 0.1, 0, -0.001};
  o.crs = crs;
  const fs::path file = dir / name;
  write_raster(file, ImageF(100, 100, 1, value), o);
  return file;
}

const GeoBox kAroundOrigin{-0.02, -0.02, 0.02, 0.02};

// EGM96's undulation at (0°, 0°) is +17.16 m (the geoid above the ellipsoid there).
TEST(ReferenceDem, Egm96HeightsGainTheGeoidUndulation) {
  test::ScratchDir dir;
  const fs::path file = flat_dem(dir.path(), "dem.tif", 100, -0.05, -0.05);
  const ReferenceDem egm96({file, "egm96"}, kAroundOrigin);
  ASSERT_TRUE(egm96.height(0, 0));
  EXPECT_NEAR(*egm96.height(0, 0), 117.16, 0.02);
  EXPECT_NE(egm96.vertical().find("egm96_15.gtx"), std::string::npos) << egm96.vertical();
  EXPECT_TRUE(egm96.warning().empty());
  const ReferenceDem ellipsoid({file, "ellipsoid"}, kAroundOrigin);
  EXPECT_NEAR(*ellipsoid.height(0, 0), 100, 1e-4);
  EXPECT_TRUE(ellipsoid.warning().empty());
  // Nothing said: ellipsoidal, with one warning that names the key.
  const ReferenceDem assumed({file, ""}, kAroundOrigin);
  EXPECT_NEAR(*assumed.height(0, 0), 100, 1e-4);
  EXPECT_NE(assumed.warning().find("dem_vertical"), std::string::npos) << assumed.warning();
  EXPECT_EQ(dem_datum_warning({file, ""}), assumed.warning());
  EXPECT_TRUE(dem_datum_warning({file, "egm96"}).empty());
}

TEST(ReferenceDem, ACompoundCrsSaysItsOwnDatum) {
  test::ScratchDir dir;
  const fs::path file = flat_dem(dir.path(), "dem.tif", 100, -0.05, -0.05, "EPSG:4326+5773");
  const ReferenceDem dem({file, ""}, kAroundOrigin);
  EXPECT_NEAR(*dem.height(0, 0), 117.16, 0.02);
  EXPECT_TRUE(dem.warning().empty());
  EXPECT_NEAR(*ReferenceDem({file, "egm96"}, kAroundOrigin).height(0, 0), 117.16, 0.02);
  // The file and the key disagree: one of them is wrong.
  const Error e = test::error_from([&] { ReferenceDem({file, "ellipsoid"}, kAroundOrigin); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(e.what()).find("dem_vertical"), std::string::npos) << e.what();
}

TEST(ReferenceDem, AGridFileGivenByPath) {
  test::ScratchDir dir;
  const fs::path file = flat_dem(dir.path(), "dem.tif", 100, -0.05, -0.05);
  const fs::path grid = "/usr/share/proj/egm96_15.gtx";
  if (!fs::exists(grid)) GTEST_SKIP() << grid << " missing (Debian's proj-data)";
  EXPECT_NEAR(*ReferenceDem({file, grid.string()}, kAroundOrigin).height(0, 0), 117.16, 0.02);
}

// A plane in UTM metres is sampled exactly by the bilinear interpolation, through PROJ.
TEST(ReferenceDem, BilinearInAProjectedCrs) {
  test::ScratchDir dir;
  ImageF plane(200, 200);
  const double e0 = 500000, n0 = 5400000, cell = 10;
  for (int r = 0; r < 200; ++r)
    for (int c = 0; c < 200; ++c) {
      const double e = e0 + (c + 0.5) * cell, n = n0 - (r + 0.5) * cell;
      plane(c, r) = static_cast<float>(100 + 0.01 * (e - e0) - 0.02 * (n0 - n));
    }
  plane(100, 100) = std::numeric_limits<float>::quiet_NaN();  // a hole: its neighbours stand in
  WriteOptions o;
  o.geotransform = std::array<double, 6>{e0, cell, 0, n0, 0, -cell};
  o.crs = "EPSG:32631";
  write_raster(dir / "utm.tif", plane, o);
  const CrsTransform to_lonlat("EPSG:32631", "EPSG:4326");
  double lon0 = e0 + 200, lat0 = n0 - 300, lon1 = e0 + 1800, lat1 = n0 - 1700;
  to_lonlat.forward(lon0, lat0), to_lonlat.forward(lon1, lat1);
  const ReferenceDem dem(
      {dir / "utm.tif", "ellipsoid"},
      {std::min(lon0, lon1), std::min(lat0, lat1), std::max(lon0, lon1), std::max(lat0, lat1)});
  for (const auto& [e, n] : {std::pair{e0 + 333.3, n0 - 777.7}, std::pair{e0 + 1234.5, n0 - 456}}) {
    double lon = e, lat = n;
    to_lonlat.forward(lon, lat);
    ASSERT_TRUE(dem.height(lon, lat));
    EXPECT_NEAR(*dem.height(lon, lat), 100 + 0.01 * (e - e0) - 0.02 * (n0 - n), 1e-3);
  }
  double lon = e0 + 1005, lat = n0 - 1005;  // the hole's centre
  to_lonlat.forward(lon, lat);
  ASSERT_TRUE(dem.height(lon, lat));
  EXPECT_NEAR(*dem.height(lon, lat), 100 + 10.05 - 20.1, 0.2);
  EXPECT_GT(dem.coverage(), 0.99);
}

TEST(ReferenceDem, CoverageAndItsAbsence) {
  test::ScratchDir dir;
  const fs::path file = flat_dem(dir.path(), "dem.tif", 5, 0.0, -0.05);  // lon 0 to 0.1
  const ReferenceDem half({file, "ellipsoid"}, kAroundOrigin);           // lon −0.02 to 0.02
  EXPECT_NEAR(half.coverage(), 0.5, 0.05);
  EXPECT_FALSE(half.height(-0.01, 0));
  const Error e = test::error_from([&] { ReferenceDem({file, "ellipsoid"}, {1, 1, 1.1, 1.1}); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(e.what()).find("does not cover"), std::string::npos) << e.what();
}

TEST(ReferenceDem, BadInputIsRefusedClearly) {
  test::ScratchDir dir;
  // No georeferencing.
  write_raster(dir / "plain.tif", ImageF(10, 10, 1, 5.0f));
  EXPECT_NE(std::string(test::error_from([&] {
                          ReferenceDem({dir / "plain.tif", ""}, kAroundOrigin);
                        }).what())
                .find("georeferencing"),
            std::string::npos);
  // An unknown datum name, and a grid file that does not exist.
  const Error unknown = test::error_from([] { check_dem_vertical("egm84", "/dem_vertical"); });
  EXPECT_EQ(unknown.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(unknown.what()).find("/dem_vertical"), std::string::npos);
  EXPECT_NE(std::string(unknown.what()).find("egm2008"), std::string::npos);
  check_dem_vertical("egm96", "k");
  check_dem_vertical("", "k");
  const fs::path file = flat_dem(dir.path(), "dem.tif", 100, -0.05, -0.05);
  const Error missing = test::error_from([&] {
    ReferenceDem({file, (dir / "nope.gtx").string()}, kAroundOrigin);
  });
  EXPECT_NE(std::string(missing.what()).find("nope.gtx"), std::string::npos) << missing.what();
  // EGM2008's grid is not in Debian's proj-data: the message names the file to get.
  if (!fs::exists("/usr/share/proj/egm08_25.gtx") &&
      !fs::exists("/usr/share/proj/us_nga_egm08_25.tif")) {
    const Error grid = test::error_from([&] { ReferenceDem({file, "egm2008"}, kAroundOrigin); });
    EXPECT_EQ(grid.kind(), ErrorKind::Input);
    EXPECT_NE(std::string(grid.what()).find("egm08_25.gtx"), std::string::npos) << grid.what();
  }
  // A CRS of another body: PROJ has no way from WGS84 longitude/latitude to it.
  const fs::path mars = flat_dem(dir.path(), "mars.tif", 1, -0.05, -0.05, "IAU_2015:49900");
  const Error body = test::error_from([&] { ReferenceDem({mars, "ellipsoid"}, kAroundOrigin); });
  EXPECT_EQ(body.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(body.what()).find("mars.tif"), std::string::npos) << body.what();
}

}  // namespace
}  // namespace diastereo::io
