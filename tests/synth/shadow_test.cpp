// Cast shadows on a hand-made height field: one 20 m box on flat ground.

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/synth/heightfield.hpp"

namespace diastereo::synth {
namespace {

struct BoxScene {
  Scene scene;
  Image<float> dsm;
};

BoxScene box_scene() {
  BoxScene b;
  b.scene.origin_e = 1000;
  b.scene.origin_n = 5000;
  b.scene.width = b.scene.height = 200;
  b.scene.spec.gsd_m = 0.5;
  b.dsm = Image<float>(200, 200, 1, 0.0f);
  for (int r = 90; r < 110; ++r)
    for (int c = 90; c < 110; ++c) b.dsm(c, r) = 20.0f;  // E 1045–1055, N 4945–4955
  return b;
}

Eigen::Vector3d towards(double elevation_deg, double azimuth_deg) {
  const double el = elevation_deg * M_PI / 180, az = azimuth_deg * M_PI / 180;
  return {std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el)};
}

TEST(Shadows, FallAwayFromTheSun) {
  const BoxScene b = box_scene();
  const HeightField field(b.scene, b.dsm);
  const Eigen::Vector3d sun = towards(45, 135);  // south-east sun: shadows go north-west
  // 45° elevation: a 20 m box casts a 20 m shadow. Points 8 m beyond its NW corner are dark,
  // the same points mirrored to the SE are lit.
  for (double d : {3.0, 8.0, 15.0}) {
    const double e_nw = 1045 - d / std::sqrt(2.0), n_nw = 4955 + d / std::sqrt(2.0);
    EXPECT_FALSE(field.sees_sky({e_nw, n_nw, 0.0}, sun)) << d;
    const double e_se = 1055 + d / std::sqrt(2.0), n_se = 4945 - d / std::sqrt(2.0);
    EXPECT_TRUE(field.sees_sky({e_se, n_se, 0.0}, sun)) << d;
  }
  // Beyond the shadow length the ground is lit again.
  EXPECT_TRUE(field.sees_sky({1045 - 25, 4955 + 25, 0.0}, sun));
  // The roof sees the sky.
  EXPECT_TRUE(field.sees_sky({1050, 4950, 20.0}, sun));
}

TEST(HeightField, RayHitsTheRoofOrTheGroundItShouldSee) {
  const BoxScene b = box_scene();
  const HeightField field(b.scene, b.dsm);
  // Straight down on the roof centre, and 10 m beside the box.
  const auto roof = field.intersect({{1050, 4950, 1000}, {0, 0, -1}});
  ASSERT_TRUE(roof);
  EXPECT_NEAR(roof->z(), 20.0, 1e-6);
  const Eigen::Vector3d oblique = Eigen::Vector3d(1, 0, -1).normalized();
  // From the west at 45°: a ray aimed at the ground just east of the box is blocked by it.
  const auto blocked = field.intersect({Eigen::Vector3d(1058, 4950, 0) - 500 * oblique, oblique});
  ASSERT_TRUE(blocked);
  EXPECT_GT(blocked->z(), 1.0);
  EXPECT_NEAR(blocked->z(), field.height(blocked->x(), blocked->y()), 1e-9);
  const auto free = field.intersect({Eigen::Vector3d(1030, 4950, 0) - 500 * oblique, oblique});
  ASSERT_TRUE(free);
  EXPECT_NEAR(free->x(), 1030, 1e-3);
  EXPECT_NEAR(free->z(), 0.0, 1e-9);
}

TEST(HeightField, NormalsPointUpAndAwayFromWalls) {
  const BoxScene b = box_scene();
  const HeightField field(b.scene, b.dsm);
  EXPECT_NEAR(field.normal(1020, 4980).z(), 1.0, 1e-12);
  // Between the last roof cell centre (E 1054.75) and the first ground one (1055.25): an
  // east-facing wall, its normal points east.
  const Eigen::Vector3d wall = field.normal(1055.0, 4950);
  EXPECT_GT(wall.x(), 0.99);
}

}  // namespace
}  // namespace diastereo::synth
