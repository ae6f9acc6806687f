// The height solver on the real Pléiades pair's RPCs: exact correspondences made by projecting
// known ground points give back their heights, and a correspondence moved off its epipolar
// curve reports the distance it was moved.

#include "diastereo/rpc/height_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::rpc {
namespace {

class HeightSolver : public ::testing::Test {
 protected:
  void SetUp() override {
    DIASTEREO_REQUIRE_DATA(left_path, "pleiades_pair/img_01.tif");
    DIASTEREO_REQUIRE_DATA(right_path, "pleiades_pair/img_02.tif");
    left_ = rpc::read_rpc(left_path);
    right_ = rpc::read_rpc(right_path);
  }

  // The right-image point of left pixel p at height h, and its ground position.
  Point2 right_of(const Point2& p, double h, rpc::Localization* ground = nullptr) const {
    const rpc::Localization g = rpc::localize(left_, p, h);
    EXPECT_TRUE(g.converged);
    if (ground) *ground = g;
    return rpc::project(right_, {g.lon, g.lat, h});
  }

  rpc::RpcModel left_, right_;
};

TEST_F(HeightSolver, RecoversTheHeightOfExactCorrespondences) {
  for (double h : {-20.0, 85.0, 300.0, 1200.0})
    for (const Point2& p : {Point2{10, 20}, Point2{512, 480}, Point2{1000, 990}}) {
      rpc::Localization ground;
      const Point2 q = right_of(p, h, &ground);
      const HeightSolution s = solve_height(left_, right_, p, q, {left_.alt_offset});
      ASSERT_TRUE(s.converged) << h;
      EXPECT_NEAR(s.h, h, 1e-4) << p.x << " " << p.y;
      EXPECT_NEAR(s.lon, ground.lon, 1e-9);
      EXPECT_NEAR(s.lat, ground.lat, 1e-9);
      EXPECT_LT(s.epipolar_error_px, 1e-6);
      EXPECT_LE(s.iterations, 10);
    }
}

TEST_F(HeightSolver, ResultDoesNotDependOnTheStart) {
  const Point2 p{300, 700};
  const Point2 q = right_of(p, 150);
  const HeightSolution a = solve_height(left_, right_, p, q, {-500});
  const rpc::Localization near = rpc::localize(left_, {301, 700}, 140);
  const HeightSolution b = solve_height(left_, right_, p, q, {140, near.lon, near.lat});
  ASSERT_TRUE(a.converged && b.converged);
  EXPECT_NEAR(a.h, b.h, 2e-5);
  EXPECT_LE(b.iterations, a.iterations);
}

// Moving q across the epipolar curve by e pixels gives an epipolar error of e and leaves the
// height unchanged; moving it along the curve changes the height.
TEST_F(HeightSolver, EpipolarErrorIsTheDistanceToTheCurve) {
  const Point2 p{600, 300};
  const double h = 100;
  const Point2 q = right_of(p, h);
  const Point2 q_up = right_of(p, h + 10);
  const double tx = q_up.x - q.x, ty = q_up.y - q.y, n = std::hypot(tx, ty);
  ASSERT_GT(n, 1.0);  // ~5 px over 10 m for this pair's base
  const Point2 across{q.x - 0.7 * ty / n, q.y + 0.7 * tx / n};
  const HeightSolution s = solve_height(left_, right_, p, across, {0});
  ASSERT_TRUE(s.converged);
  EXPECT_NEAR(s.epipolar_error_px, 0.7, 1e-3);
  EXPECT_NEAR(s.h, h, 1e-3);
  const Point2 along{q.x + 1.0 * tx / n, q.y + 1.0 * ty / n};
  const HeightSolution t = solve_height(left_, right_, p, along, {0});
  EXPECT_NEAR(t.h, h + 10 / n, 0.01);
  EXPECT_LT(t.epipolar_error_px, 1e-3);
}

TEST_F(HeightSolver, ParallelLinesOfSightHaveNoHeight) {
  const Point2 p{500, 500};
  const HeightSolution s = solve_height(left_, left_, p, p, {0});
  EXPECT_FALSE(s.converged);
  EXPECT_TRUE(std::isnan(s.h));
}

}  // namespace
}  // namespace diastereo::rpc
