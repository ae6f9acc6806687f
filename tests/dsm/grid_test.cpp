// DSM grids: s2p's alignment rule, --bounds moved outward, --like read from a raster, and the
// geotransform/cell-centre convention (pixel-is-area, top-left corner).

#include "diastereo/dsm/grid.hpp"

#include <gtest/gtest.h>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {

Bounds box(double x0, double y0, double x1, double y1) {
  Bounds b;
  b.add(x0, y0), b.add(x1, y1);
  return b;
}

TEST(Grid, CloudBoundsFollowS2psAlignmentRule) {
  const Grid g = grid_for_points(box(10.2, 20.1, 12.7, 21.6), 0.5, 32631);
  EXPECT_DOUBLE_EQ(g.x_min, 10.0);
  EXPECT_DOUBLE_EQ(g.y_max, 22.0);
  EXPECT_EQ(g.width, 6);   // 1 + ⌊(12.7 − 10)/0.5⌋
  EXPECT_EQ(g.height, 5);  // 1 − ⌊(20.1 − 22)/0.5⌋
  EXPECT_EQ(g.epsg, 32631);
  EXPECT_EQ(g.col_of(12.7), 5);
  EXPECT_EQ(g.row_of(20.1), 3);
  const Grid negative = grid_for_points(box(-3.3, -7.9, -1.1, -7.6), 0.5, 32631);
  EXPECT_DOUBLE_EQ(negative.x_min, -3.5);
  EXPECT_DOUBLE_EQ(negative.y_max, -7.5);
  EXPECT_EQ(negative.width, 5);
  EXPECT_EQ(negative.height, 2);  // 1 − ⌊(−7.9 + 7.5)/0.5⌋
  EXPECT_EQ(test::error_from([] { grid_for_points(Bounds{}, 0.5, 1); }).kind(), ErrorKind::Input);
}

TEST(Grid, BoxIsMovedOutwardToMultiplesOfTheResolution) {
  const Grid g = grid_for_box(box(10.2, 20.1, 12.7, 21.6), 0.5, 32631);
  EXPECT_DOUBLE_EQ(g.x_min, 10.0);
  EXPECT_DOUBLE_EQ(g.y_max, 22.0);
  EXPECT_EQ(g.width, 6);
  EXPECT_EQ(g.height, 4);
  const Grid exact = grid_for_box(box(0, 0, 2, 1), 0.5, 32631);
  EXPECT_EQ(exact.width, 4);
  EXPECT_EQ(exact.height, 2);
  EXPECT_EQ(test::error_from([] { grid_for_box(box(1, 1, 1, 2), 0.5, 1); }).kind(),
            ErrorKind::Usage);
  EXPECT_EQ(test::error_from([] { grid_for_box(box(0, 0, 1, 1), -1, 1); }).kind(),
            ErrorKind::Usage);
  EXPECT_EQ(test::error_from([] { grid_for_box(box(0, 0, 1e7, 1e7), 1e-3, 1); }).kind(),
            ErrorKind::Usage);
}

TEST(Grid, GeotransformIsTheTopLeftCornerAndCentresAreHalfACellIn) {
  Grid g;
  g.x_min = 100, g.y_max = 200, g.dx = 0.5, g.dy = 2, g.width = 4, g.height = 3;
  EXPECT_EQ(g.geotransform(), (std::array<double, 6>{100, 0.5, 0, 200, 0, -2}));
  EXPECT_EQ(g.cell_centre(0, 0), (Point2{100.25, 199}));
  EXPECT_EQ(g.cell_centre(3, 2), (Point2{101.75, 195}));
  EXPECT_EQ(g.col_of(100.25), 0);
  EXPECT_EQ(g.col_of(100.5), 1);
  EXPECT_EQ(g.row_of(198.0), 1);
  EXPECT_EQ(g.col_of(99.99), -1);
}

TEST(Grid, LikeTakesTheRastersGridAndCrs) {
  test::ScratchDir dir;
  io::WriteOptions options;
  options.geotransform = std::array<double, 6>{355000, 0.5, 0, 7650000, 0, -0.5};
  options.crs = "EPSG:32740";
  io::write_raster(dir / "gt.tif", ImageF(7, 5, 1, 1.f), options);
  const Grid g = grid_like(dir / "gt.tif");
  EXPECT_EQ(g.geotransform(), *options.geotransform);
  EXPECT_EQ(g.width, 7);
  EXPECT_EQ(g.height, 5);
  EXPECT_EQ(g.epsg, 32740);
  EXPECT_EQ(g.crs(), "EPSG:32740");

  io::write_raster(dir / "plain.tif", ImageF(7, 5, 1, 1.f));
  const Error error = test::error_from([&] { grid_like(dir / "plain.tif"); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(error.what()).find("geotransform"), std::string::npos) << error.what();
  options.geotransform = std::array<double, 6>{355000, 0.5, 0, 7650000, 0, 0.5};
  io::write_raster(dir / "south_up.tif", ImageF(7, 5, 1, 1.f), options);
  EXPECT_EQ(test::error_from([&] { grid_like(dir / "south_up.tif"); }).kind(), ErrorKind::Input);
}

}  // namespace
}  // namespace diastereo::dsm
