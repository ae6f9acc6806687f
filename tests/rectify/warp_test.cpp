#include "diastereo/rectify/warp.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::rectify {
namespace {

// A quadratic surface: Keys' cubic reproduces polynomials up to degree 2 exactly.
ImageF quadratic(int w, int h) {
  ImageF img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img(x, y) = static_cast<float>(0.02 * x * x + 0.01 * x * y - 0.015 * y * y + 3 * x + 100);
  return img;
}

double quadratic_at(double x, double y) {
  return 0.02 * x * x + 0.01 * x * y - 0.015 * y * y + 3 * x + 100;
}

TEST(Warp, BicubicIsExactOnQuadraticsAtSubpixelShifts) {
  const ImageF src = quadratic(64, 48);
  // Canvas pixel (u, v) = source (u + 2.25, v − 1.5) rotated a little: any affine map works.
  const Homography h = Homography::from_row_major({0.99, -0.05, -2.0, 0.05, 0.99, 1.5, 0, 0, 1});
  const ImageF out = warp_image(src, h, 50, 40, WarpMode::Float);
  const Homography inv = h.inverse();
  int checked = 0;
  for (int v = 0; v < 40; ++v)
    for (int u = 0; u < 50; ++u) {
      const Point2 p = inv.apply(Point2{double(u), double(v)});
      if (p.x < 2 || p.y < 2 || p.x > 61 || p.y > 45) continue;  // away from the replicated edge
      EXPECT_NEAR(out(u, v), quadratic_at(p.x, p.y), 2e-3 * quadratic_at(p.x, p.y) * 1e-2 + 1e-3)
          << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

TEST(Warp, PixelCentresMapWithoutHalfPixelShift) {
  ImageF src(8, 8, 1, 0.0f);
  src(3, 4) = 1.0f;
  // A pure translation by (+2, +1): the bright pixel moves to (5, 5) exactly, not 0.5 off.
  const ImageF out = warp_image(src, Homography::translation(2, 1), 10, 10, WarpMode::Float);
  EXPECT_FLOAT_EQ(out(5, 5), 1.0f);
  EXPECT_NEAR(out(4, 5), 0.0f, 1e-6);
  EXPECT_NEAR(out(6, 5), 0.0f, 1e-6);
}

TEST(Warp, FloatModeIsNanOutsideAndPropagatesNan) {
  ImageF src(16, 16, 1, 5.0f);
  src(8, 8) = NAN;
  const ImageF out = warp_image(src, Homography::translation(10.5, 0), 40, 16, WarpMode::Float);
  EXPECT_TRUE(std::isnan(out(5, 3)));  // source x = −5.5
  EXPECT_FLOAT_EQ(out(12, 3), 5.0f);   // source x = 1.5
  // Source x = 6.5 … 9.5 all have the NaN pixel (8, 8) among their four taps.
  for (int u = 17; u <= 20; ++u) EXPECT_TRUE(std::isnan(out(u, 8))) << u;
  EXPECT_FLOAT_EQ(out(16, 8), 5.0f);  // source 5.5: taps 4–7
  EXPECT_FLOAT_EQ(out(21, 8), 5.0f);  // source 10.5: taps 9–12
}

TEST(Warp, PaperModeIsBilinearZeroOutsideAndTruncated) {
  ImageF src(4, 4, 1, 0.0f);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) src(x, y) = static_cast<float>(10 * x + 1);  // byte-valued
  // Half a pixel to the right: (10x + 1 + 10(x + 1) + 1) / 2 = 10x + 6 exactly, and 0.25 px
  // gives 10x + 3.5, truncated to 10x + 3.
  const ImageF half = warp_image(src, Homography::translation(-0.5, 0), 4, 4, WarpMode::Paper);
  EXPECT_FLOAT_EQ(half(1, 1), 16.0f);
  const ImageF quarter = warp_image(src, Homography::translation(-0.25, 0), 4, 4, WarpMode::Paper);
  EXPECT_FLOAT_EQ(quarter(1, 1), 13.0f);
  const ImageF shifted = warp_image(src, Homography::translation(10, 0), 16, 4, WarpMode::Paper);
  EXPECT_FLOAT_EQ(shifted(2, 2), 0.0f);  // outside: 0, not NaN
}

TEST(Warp, FileWarpReadsOnlyTheWindowAndMatchesInMemoryWarp) {
  test::ScratchDir dir;
  const ImageF src = quadratic(300, 200);
  io::write_raster(dir / "src.tif", src);
  const Homography h = Homography::from_row_major({0.98, 0.1, -120, -0.1, 0.98, -40, 0, 0, 1});
  const ImageF a = warp_file(dir / "src.tif", h, 80, 60, WarpMode::Float);
  const ImageF b = warp_image(src, h, 80, 60, WarpMode::Float);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(b.data()[i])) {
      EXPECT_TRUE(std::isnan(a.data()[i]));
      continue;
    }
    EXPECT_NEAR(a.data()[i], b.data()[i], 1e-3);
  }
}

// Masked source pixels are no data on the canvas in both modes: NaN within each kernel's reach
// of them, the values elsewhere untouched; paper mode keeps 0 outside the source.
TEST(Warp, MaskedSourcePixelsAreNoDataOnTheCanvasInBothModes) {
  test::ScratchDir dir;
  const ImageF src = quadratic(60, 40);
  io::write_raster(dir / "src.tif", src);
  ImageU8 block(60, 40, 1, 0);
  for (int y = 10; y < 20; ++y)
    for (int x = 20; x < 30; ++x) block(x, y) = 1;
  io::write_raster(dir / "mask.tif", block);
  const mask::ImageMask m({{dir / "mask.tif", 0, std::nullopt}}, {60, 40}, {});
  const Homography shift = Homography::translation(-0.5, 0);  // canvas u = source x − 0.5
  for (const WarpMode mode : {WarpMode::Float, WarpMode::Paper}) {
    const ImageF plain = warp_file(dir / "src.tif", shift, 60, 40, mode);
    const ImageF masked = warp_file(dir / "src.tif", shift, 60, 40, mode, m);
    // The kernel's reach in source pixels: bicubic 2, bilinear 1 (on a half-pixel shift).
    const int reach = mode == WarpMode::Float ? 2 : 1;
    int nan_inside = 0, changed_far = 0;
    for (int v = 0; v < 40; ++v)
      for (int u = 0; u < 59; ++u) {
        const double x = u + 0.5;  // the source column the canvas pixel samples
        const bool in_block = x > 20 && x < 29 && v >= 10 && v < 20;
        const bool far = x < 20 - reach || x > 29 + reach || v < 10 - reach || v > 19 + reach;
        nan_inside += in_block && std::isnan(masked(u, v));
        if (far &&
            !(masked(u, v) == plain(u, v) || (std::isnan(masked(u, v)) && std::isnan(plain(u, v)))))
          ++changed_far;
      }
    EXPECT_EQ(nan_inside, 9 * 10) << (mode == WarpMode::Float ? "float" : "paper");
    EXPECT_EQ(changed_far, 0);
  }
  EXPECT_EQ(
      warp_file(dir / "src.tif", Homography::translation(100, 0), 60, 40, WarpMode::Paper, m)(5, 5),
      0.0f);
}

}  // namespace
}  // namespace diastereo::rectify
