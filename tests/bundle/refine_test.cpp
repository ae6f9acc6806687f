// Correlation refinement of tie points: a textured chip and its copy moved by a known
// sub-pixel shift, straight and rotated.

#include "diastereo/bundle/refine.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace diastereo::bundle {
namespace {

// A smooth random-ish texture defined everywhere, so that a moved copy is exact.
double texture(double x, double y) {
  return 100 + 30 * std::sin(0.7 * x + 0.3 * y) + 20 * std::cos(0.45 * y - 0.2 * x) +
         15 * std::sin(0.9 * x * 0.5 + 1.1 * y * 0.5 + 0.3 * std::sin(0.2 * x));
}

// The chip whose pixel (x, y) sees texture(T(x, y)), T = rotation by `angle` then shift.
Chip chip_of(double angle, double sx, double sy) {
  Chip c{ImageF(64, 64), {100, 200}};
  const double ca = std::cos(angle), sa = std::sin(angle);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double u = x - 32, v = y - 32;
      c.pixels(x, y) = static_cast<float>(texture(ca * u - sa * v + sx, sa * u + ca * v + sy));
    }
  return c;
}

TEST(RefineTiePoint, FindsASubPixelShift) {
  const Chip left = chip_of(0, 0, 0);
  const Chip right = chip_of(0, -0.3, 0.2);  // texture point (0,0) sits at right (0.3, −0.2)
  const Point2 pl{132, 232};
  const auto p = refine_tie_point(left, pl, right, {132, 232}, LocalAffine{});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, 132.3, 0.03);
  EXPECT_NEAR(p->y, 231.8, 0.03);
}

TEST(RefineTiePoint, FollowsTheLocalAffineMapOfARotatedImage) {
  const double angle = 1.0;  // 57°
  const Chip left = chip_of(0, 0, 0);
  const Chip right = chip_of(angle, 0.4, -0.25);
  // Left offset (i, j) from the centre sees texture (i, j); right pixel (u, v) sees
  // R(u, v) + s, so the right offset is R⁻¹((i, j) − s).
  const double ca = std::cos(angle), sa = std::sin(angle);
  const LocalAffine m{ca, sa, -sa, ca};
  const Point2 expected{132 + ca * -0.4 + sa * 0.25, 232 - sa * -0.4 + ca * 0.25};
  const auto p = refine_tie_point(left, {132, 232}, right, {132.5, 231.5}, m);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, expected.x, 0.05);
  EXPECT_NEAR(p->y, expected.y, 0.05);
  // Without the affine map the windows disagree: refused, or off.
  const auto straight = refine_tie_point(left, {132, 232}, right, {132.5, 231.5}, LocalAffine{});
  EXPECT_TRUE(!straight || std::hypot(straight->x - expected.x, straight->y - expected.y) > 0.05);
}

TEST(RefineTiePoint, RefusesFlatWindowsAndWindowsOffTheChip) {
  const Chip flat{ImageF(64, 64, 1, 7.f), {0, 0}};
  const Chip textured = chip_of(0, 0, 0);
  EXPECT_FALSE(refine_tie_point(flat, {32, 32}, flat, {32, 32}, LocalAffine{}));
  EXPECT_FALSE(refine_tie_point(textured, {101, 201}, textured, {101, 201}, LocalAffine{}));
}

}  // namespace
}  // namespace diastereo::bundle
