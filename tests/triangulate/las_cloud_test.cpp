// triangulate's LAS cloud (write_las_cloud): the PLY's points in the PLY's order, colours × 257,
// intensity from the image's own grey value, the epipolar error and the pair index per point.

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/io/las.hpp"
#include "diastereo/triangulate/products.hpp"
#include "support/test_support.hpp"

namespace diastereo::triangulate {
namespace {

// A w×h grid of points, every third one without a height; x, y in UTM 31N.
RectifiedPoints grid_points(int w, int h) {
  RectifiedPoints p;
  p.epsg = 32631;
  p.height = ImageF(w, h, 1, NAN);
  p.epipolar_error = ImageF(w, h, 1, NAN);
  p.x = Image<double>(w, h, 1, 0);
  p.y = Image<double>(w, h, 1, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      p.x(u, v) = 500000.25 + u * 0.7;
      p.y(u, v) = 4800000.75 - v * 0.7;
      if ((u + w * v) % 3 != 2) p.height(u, v) = 100.0f + 0.01f * u - 0.02f * v;
      p.epipolar_error(u, v) = 0.001f * (u + w * v);
    }
  return p;
}

TEST(LasCloud, IsThePlyCloudWithIntensityAndPairIndex) {
  test::ScratchDir dir;
  const RectifiedPoints points = grid_points(150, 70);  // 70 rows: two chunks of rows
  ImageF image(150, 70, 2, 0);                          // two bands: intensity is their mean
  for (int v = 0; v < 70; ++v)
    for (int u = 0; u < 150; ++u) image(u, v, 0) = 100 + 7 * u, image(u, v, 1) = 300 + 5 * v;
  image(3, 0, 0) = 1e6;  // clamped to 65535
  const std::uint64_t n = write_las_cloud(dir / "cloud.las", points, image, 5);
  const io::PlyCloud ply = make_cloud(points, image);
  ASSERT_EQ(n, ply.size());
  const io::LasPoints las = io::read_las(dir / "cloud.las");
  ASSERT_EQ(las.size(), ply.size());
  double worst = 0;
  for (std::size_t i = 0; i < ply.xyz.size(); ++i)
    worst = std::max(worst, std::abs(las.xyz[i] - ply.xyz[i]));
  EXPECT_LE(worst, 0.0005 + 1e-9);
  for (std::size_t i = 0; i < ply.rgb.size(); ++i) ASSERT_EQ(las.rgb[i], 257 * ply.rgb[i]) << i;
  ASSERT_EQ(las.extras.size(), 2u);
  for (std::size_t i = 0; i < ply.size(); ++i) {
    ASSERT_EQ(las.extras[0][i], ply.extras[0][i]) << i;  // the same float32
    ASSERT_EQ(las.extras[1][i], 5) << i;
    ASSERT_EQ(las.point_source[i], 5) << i;
  }
  // Points in row order over the finite heights: the k-th is pixel (u, v) of the k-th height.
  std::size_t k = 0;
  for (int v = 0; v < 70; ++v)
    for (int u = 0; u < 150; ++u) {
      if (!std::isfinite(points.height(u, v))) continue;
      const double grey = 0.5 * (image(u, v, 0) + image(u, v, 1));
      ASSERT_EQ(las.intensity[k], std::min(65535.0, std::round(grey))) << u << " " << v;
      ++k;
    }
  EXPECT_EQ(las.intensity[2], 65535);  // pixel (3, 0): (1e6 + 300) / 2, clamped
}

TEST(LasCloud, WithoutColoursHasNoIntensityNorRgb) {
  test::ScratchDir dir;
  const RectifiedPoints points = grid_points(10, 4);
  ASSERT_GT(write_las_cloud(dir / "cloud.las", points, ImageF(), 0), 0u);
  const io::LasPoints las = io::read_las(dir / "cloud.las");
  for (std::size_t i = 0; i < las.size(); ++i) {
    EXPECT_EQ(las.intensity[i], 0);
    EXPECT_EQ(las.rgb[3 * i], 0);
  }
}

}  // namespace
}  // namespace diastereo::triangulate
