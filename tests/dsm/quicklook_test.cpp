// The DSM quicklook: colour map ends, hillshade orientation, and the picture's layout (map,
// nodata colour, scale bar, legend).

#include "diastereo/dsm/quicklook.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::dsm {
namespace {

TEST(Quicklook, ColourMapEndsAndClamps) {
  EXPECT_EQ(height_colour(1.0), (std::array<std::uint8_t, 3>{250, 250, 250}));
  EXPECT_EQ(height_colour(0.0), (std::array<std::uint8_t, 3>{20, 90, 120}));
  EXPECT_EQ(height_colour(-3.0), height_colour(0.0));
  EXPECT_EQ(height_colour(7.0), height_colour(1.0));
}

TEST(Quicklook, HillshadeIsLitFromTheNorthWest) {
  ImageF flat(5, 5, 1, 3.f), facing_sun(5, 5), facing_away(5, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x) {
      facing_sun(x, y) = static_cast<float>(x + y);  // rises to the east and the south
      facing_away(x, y) = static_cast<float>(-x - y);
    }
  flat(0, 0) = std::nanf("");
  const ImageF f = hillshade(flat, 1, 1), s = hillshade(facing_sun, 1, 1),
               a = hillshade(facing_away, 1, 1);
  EXPECT_NEAR(f(2, 2), std::sqrt(0.5), 1e-6);
  EXPECT_TRUE(std::isnan(f(0, 0)));
  EXPECT_NEAR(f(1, 1), std::sqrt(0.5), 1e-6);  // NaN neighbour replaced by the centre
  // Slope (1, 1) per metre facing the sun at 45°: cos of the angle between normal and sun.
  const double normal_dot_sun = (std::sqrt(2.0) * std::sqrt(0.5) + std::sqrt(0.5)) / std::sqrt(3.0);
  EXPECT_NEAR(s(2, 2), normal_dot_sun, 1e-6);
  EXPECT_LT(a(2, 2), f(2, 2));
}

TEST(Quicklook, PictureHasMapLegendAndScaleBar) {
  ImageF dsm(64, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) dsm(x, y) = static_cast<float>(x);
  dsm(10, 10) = std::nanf("");
  Grid grid;
  grid.width = 64, grid.height = 32, grid.dx = grid.dy = 0.5;
  const ImageU8 picture = render_quicklook(dsm, grid);
  ASSERT_EQ(picture.bands(), 3);
  EXPECT_GT(picture.width(), 256);  // 64 cells enlarged 4 times, then the legend
  EXPECT_GT(picture.height(), 128);
  for (int b = 0; b < 3; ++b) EXPECT_EQ(picture(4 * 10 + 1, 4 * 10 + 1, b), 60);  // nodata grey
  // The scale bar under the map: 64 cells × 0.5 m → 32 m wide, bar of 5 m = 40 px.
  int black = 0;
  for (int x = 0; x < 256; ++x) black += picture(x, 128 + 9, 0) == 0 && picture(x, 128 + 9, 1) == 0;
  EXPECT_GE(black, 40);
  // The legend bar: white (highest) at its top, the lowest colour at its bottom.
  EXPECT_EQ(picture(256 + 20, 10, 0), 250);

  test::ScratchDir dir;
  write_quicklook(dir / "q.png", dsm, grid);
  const io::RasterInfo info = io::raster_info(dir / "q.png");
  EXPECT_EQ(info.driver, "PNG");
  EXPECT_EQ(info.band_count(), 3);
  EXPECT_EQ(info.width, picture.width());
}

}  // namespace
}  // namespace diastereo::dsm
