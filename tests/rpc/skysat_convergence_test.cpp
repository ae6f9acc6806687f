// The SkySat file's top-left corner: a known hard case for iterative localization.

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::rpc {
namespace {

constexpr const char* kSkySat = "rpc/20191015_073816_ssc1d3_0011_basic_l1a_panchromatic_dn_RPC.TXT";

// rpcm's localization_iterative (docs/design/rectification.md §1.3), restated from its description
// to show what it does on this file: start at normalised (−1, −1), project the point and two
// neighbours at ±ε, and move each coordinate along its own basis vector as if they were
// orthogonal (ε = 2 on the first step, 0.1 after), until |r| < 1e-9 or 100 iterations.
bool rpcm_scheme_converges(const RpcModel& m, const Point2& pixel, double h) {
  const auto f = [&](double L, double P) {
    const Point2 p =
        project(m, {L * m.lon_scale + m.lon_offset, P * m.lat_scale + m.lat_offset, h});
    return Point2{(p.x - m.col_offset) / m.col_scale, (p.y - m.row_offset) / m.row_scale};
  };
  const Point2 target{(pixel.x - m.col_offset) / m.col_scale,
                      (pixel.y - m.row_offset) / m.row_scale};
  double L = -1, P = -1, eps = 2;
  for (int it = 0; it < 100; ++it) {
    const Point2 x0 = f(L, P), x1 = f(L + eps, P), x2 = f(L, P + eps);
    const Point2 e1{x1.x - x0.x, x1.y - x0.y}, e2{x2.x - x0.x, x2.y - x0.y},
        u{target.x - x0.x, target.y - x0.y};
    if (!std::isfinite(u.x) || !std::isfinite(u.y)) return false;
    if (u.x * u.x + u.y * u.y < 1e-18) return true;
    L += eps * (u.x * e1.x + u.y * e1.y) / (e1.x * e1.x + e1.y * e1.y);
    P += eps * (u.x * e2.x + u.y * e2.y) / (e2.x * e2.x + e2.y * e2.y);
    eps = 0.1;
  }
  return false;
}

TEST(SkySatCorner, NewtonConvergesWhereTheSeparableSchemeDoesNot) {
  DIASTEREO_REQUIRE_DATA(path, kSkySat);
  const RpcModel m = read_rpc(path);
  const Point2 corner{0, 0};
  // The known behaviour of rpcm's scheme, measured here: no convergence within 100 iterations
  // at 70 m, convergence at 90 m. The update ignores the coupling of lon and lat (it is not a
  // Newton step), so whether it settles depends on where (−1, −1) falls relative to the root;
  // this model's unusual LAT_SCALE = LONG_SCALE = 1° puts the corner's root far from it.
  EXPECT_FALSE(rpcm_scheme_converges(m, corner, 70.0));
  EXPECT_TRUE(rpcm_scheme_converges(m, corner, 90.0));
  // Newton with the full 2×2 Jacobian from the model centre converges at both heights, and
  // says so per point; the result really is the pre-image of the corner.
  for (double h : {70.0, 90.0}) {
    const Localization g = localize(m, corner, h);
    EXPECT_TRUE(g.converged) << h;
    EXPECT_LE(g.iterations, 10) << h;
    EXPECT_LT(distance(project(m, {g.lon, g.lat, h}), corner), 1e-6) << h;
  }
}

TEST(SkySatCorner, IterationCapIsReportedNotThrown) {
  DIASTEREO_REQUIRE_DATA(path, kSkySat);
  const RpcModel m = read_rpc(path);
  LocalizeOptions one_step;
  one_step.max_iterations = 1;
  const Localization g = localize(m, {0, 0}, 70.0, one_step);
  EXPECT_FALSE(g.converged);  // one Newton step cannot reach 1e-9 from the centre
  EXPECT_EQ(g.iterations, 1);
  EXPECT_GT(g.residual_px, 1e-3);
}

}  // namespace
}  // namespace diastereo::rpc
