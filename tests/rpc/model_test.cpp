#include "diastereo/rpc/model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "diastereo/core/error.hpp"
#include "rpc/synthetic_rpc.hpp"

namespace diastereo::rpc {
namespace {

using test::synthetic_rpc;

TEST(RpcModel, ProjectionOfTheOffsetsIsTheImageOffset) {
  RpcModel m = synthetic_rpc();
  // At normalised (0, 0, 0) only the constant terms remain: x = col_scale·c0/d0 + col_offset.
  const Point2 p = project(m, {m.lon_offset, m.lat_offset, m.alt_offset});
  EXPECT_NEAR(p.x, m.col_scale * m.col_num[0] + m.col_offset, 1e-9);
  EXPECT_NEAR(p.y, m.row_scale * m.row_num[0] + m.row_offset, 1e-9);
}

TEST(RpcModel, MonomialsFollowTheStandardTermOrder) {
  const double L = 0.3, P = -0.7, H = 0.2;
  const Polynomial t = monomials(L, P, H);
  const Polynomial expected = {1,         L,         P,         H,         L * P,
                               L * H,     P * H,     L * L,     P * P,     H * H,
                               P * L * H, L * L * L, L * P * P, L * H * H, L * L * P,
                               P * P * P, P * H * H, L * L * H, P * P * H, H * H * H};
  for (int i = 0; i < 20; ++i) EXPECT_DOUBLE_EQ(t[i], expected[i]) << "term " << i + 1;
}

TEST(RpcModel, AnalyticJacobianMatchesCentralDifferences) {
  const RpcModel m = synthetic_rpc();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const GeoPoint g{m.lon_offset + u(rng) * m.lon_scale, m.lat_offset + u(rng) * m.lat_scale,
                     m.alt_offset + u(rng) * m.alt_scale};
    ProjectionJacobian j;
    project(m, g, &j);
    const double e_deg = 1e-7, e_h = 1e-3;
    const auto diff = [&](GeoPoint a, GeoPoint b, double step) {
      const Point2 pa = project(m, a), pb = project(m, b);
      return Point2{(pa.x - pb.x) / (2 * step), (pa.y - pb.y) / (2 * step)};
    };
    const Point2 dlon = diff({g.lon + e_deg, g.lat, g.h}, {g.lon - e_deg, g.lat, g.h}, e_deg);
    const Point2 dlat = diff({g.lon, g.lat + e_deg, g.h}, {g.lon, g.lat - e_deg, g.h}, e_deg);
    const Point2 dh = diff({g.lon, g.lat, g.h + e_h}, {g.lon, g.lat, g.h - e_h}, e_h);
    // Pixels per degree are ~1e5 here: a relative 1e-6 is far below any wrong-term error.
    EXPECT_NEAR(j.dx_dlon, dlon.x, 1e-6 * std::abs(dlon.x) + 1e-3);
    EXPECT_NEAR(j.dy_dlon, dlon.y, 1e-6 * std::abs(dlon.x) + 1e-3);
    EXPECT_NEAR(j.dx_dlat, dlat.x, 1e-6 * std::abs(dlat.y) + 1e-3);
    EXPECT_NEAR(j.dy_dlat, dlat.y, 1e-6 * std::abs(dlat.y) + 1e-3);
    EXPECT_NEAR(j.dx_dh, dh.x, 1e-7);
    EXPECT_NEAR(j.dy_dh, dh.y, 1e-7);
  }
}

TEST(RpcModel, LocalizeInvertsProjectionPerPoint) {
  const RpcModel m = synthetic_rpc();
  std::vector<Point2> pixels;
  std::vector<double> heights;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j) {
      pixels.push_back({m.col_offset + (i / 5.0 - 1.0) * m.col_scale,
                        m.row_offset + (j / 5.0 - 1.0) * m.row_scale});
      heights.push_back(m.alt_offset + ((i + j) % 5 / 2.0 - 1.0) * m.alt_scale);
    }
  const std::vector<Localization> ground = localize(m, pixels, heights);
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    ASSERT_TRUE(ground[k].converged) << k;
    EXPECT_LE(ground[k].iterations, 10) << "Newton should converge quadratically";
    const Point2 back = project(m, {ground[k].lon, ground[k].lat, heights[k]});
    EXPECT_LT(distance(back, pixels[k]), 1e-6) << k;
    EXPECT_LT(ground[k].residual_px, 1e-5);
  }
}

TEST(RpcModel, NonConvergingPointIsFlaggedWithoutAbortingTheBatch) {
  RpcModel m = synthetic_rpc();
  // A pole of the column denominator inside the domain: no root can be reached there.
  const std::vector<Point2> pixels = {{m.col_offset, m.row_offset}, {1e12, 1e12}};
  const std::vector<double> heights = {m.alt_offset};
  const std::vector<Localization> out = localize(m, pixels, heights);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].converged);
  EXPECT_FALSE(out[1].converged);
  EXPECT_GT(out[1].residual_px, 1.0);
}

TEST(RpcModel, HeightCountMustMatchPixelCount) {
  const RpcModel m = synthetic_rpc();
  const std::vector<Point2> pixels(3);
  const std::vector<double> heights(2);
  EXPECT_THROW(localize(m, pixels, heights), Error);
}

TEST(RpcModel, CropShiftsImageCoordinatesOnly) {
  const RpcModel m = synthetic_rpc();
  const RpcModel c = cropped(m, 150, 37.5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int k = 0; k < 20; ++k) {
    const GeoPoint g{m.lon_offset + u(rng) * m.lon_scale, m.lat_offset + u(rng) * m.lat_scale,
                     m.alt_offset + u(rng) * m.alt_scale};
    const Point2 full = project(m, g), crop = project(c, g);
    EXPECT_NEAR(crop.x, full.x - 150, 1e-9);
    EXPECT_NEAR(crop.y, full.y - 37.5, 1e-9);
  }
}

TEST(RpcModel, ScaleFollowsThePixelCentreConvention) {
  const RpcModel m = synthetic_rpc();
  for (double factor : {0.5, 2.0, 1.0 / 3.0}) {
    const RpcModel s = scaled(m, factor);
    const GeoPoint g{m.lon_offset + 0.01, m.lat_offset - 0.005, 100.0};
    const Point2 full = project(m, g), zoomed = project(s, g);
    // Pixel centres: the edge −0.5 stays at −0.5, so x' = (x + 0.5)·f − 0.5.
    EXPECT_NEAR(zoomed.x, (full.x + 0.5) * factor - 0.5, 1e-9) << factor;
    EXPECT_NEAR(zoomed.y, (full.y + 0.5) * factor - 0.5, 1e-9) << factor;
  }
  EXPECT_THROW(scaled(m, 0.0), Error);
  EXPECT_THROW(scaled(m, -2.0), Error);
}

TEST(RpcModel, ValidateNamesTheBadField) {
  RpcModel m = synthetic_rpc();
  m.lat_scale = 0.0;
  try {
    validate(m, "model.txt");
    FAIL() << "zero scale accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Input);
    EXPECT_NE(std::string(e.what()).find("model.txt"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("LAT_SCALE"), std::string::npos);
  }
  m = synthetic_rpc();
  m.col_num[7] = std::nan("");
  EXPECT_THROW(validate(m, "x"), Error);
  m = synthetic_rpc();
  m.row_den.fill(0.0);
  EXPECT_THROW(validate(m, "x"), Error);
  m = synthetic_rpc();
  EXPECT_NO_THROW(validate(m, "x"));
  m.lat_scale = -0.02;  // Planet files have negative scales: legal
  EXPECT_NO_THROW(validate(m, "x"));
}

}  // namespace
}  // namespace diastereo::rpc
