#include "diastereo/synth/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/core/error.hpp"

namespace diastereo::synth {
namespace {

PushbroomSpec oblique_view() {
  PushbroomSpec s;
  s.target = {435000, 3358000, 10};
  s.incidence_deg = 25;
  s.azimuth_deg = 120;
  return s;
}

TEST(PushbroomCamera, TargetIsImagedAtTheImageCentre) {
  const PushbroomCamera cam(oblique_view());
  const Point2 p = cam.project(oblique_view().target);
  EXPECT_NEAR(p.x, 255.5, 1e-9);
  EXPECT_NEAR(p.y, 255.5, 1e-9);
}

TEST(PushbroomCamera, RayAndProjectionAreInverse) {
  const PushbroomCamera cam(oblique_view());
  for (const Point2 px : {Point2{0, 0}, Point2{511, 0}, Point2{100.25, 400.75}, Point2{511, 511}}) {
    const Ray r = cam.ray(px);
    for (double s : {5.9e5, 6.6e5, 7e5}) {
      const Point2 back = cam.project(r.origin + s * r.direction);
      EXPECT_NEAR(back.x, px.x, 1e-7);
      EXPECT_NEAR(back.y, px.y, 1e-7);
    }
  }
}

TEST(PushbroomCamera, SamplesTheGroundAtItsGsd) {
  const PushbroomSpec spec = oblique_view();
  const PushbroomCamera cam(spec);
  // The ground footprint of one pixel step, intersected with the level plane at the target.
  const auto ground = [&](Point2 px) {
    const Ray r = cam.ray(px);
    const double s = (spec.target.z() - r.origin.z()) / r.direction.z();
    return Eigen::Vector3d(r.origin + s * r.direction);
  };
  const Eigen::Vector3d c = ground({255.5, 255.5});
  const double along_x = (ground({256.5, 255.5}) - c).norm();
  const double along_y = (ground({255.5, 256.5}) - c).norm();
  EXPECT_NEAR(along_x, 0.5, 1e-3);
  EXPECT_NEAR(along_y, 0.5, 0.03);  // rows step along the scan-plane normal: ≥ gsd off-axis
}

TEST(PushbroomCamera, HigherPointsShiftTowardsTheSatellite) {
  const PushbroomSpec spec = oblique_view();
  const PushbroomCamera cam(spec);
  const Point2 low = cam.project(spec.target);
  const Point2 high = cam.project(spec.target + Eigen::Vector3d(0, 0, 100));
  // Relief displacement: seen from azimuth 120°, a point 100 m up lies on the line of sight of
  // the ground point 100·tan(25°) m *away* from the satellite (buildings lean away from nadir).
  const double d = 100 * std::tan(25 * M_PI / 180);
  const Eigen::Vector3d towards(std::sin(120 * M_PI / 180), std::cos(120 * M_PI / 180), 0);
  const Point2 ground = cam.project(spec.target - d * towards);
  EXPECT_NEAR(high.x, ground.x, 0.05);
  EXPECT_NEAR(high.y, ground.y, 0.05);
  EXPECT_GT(distance(high, low), 80);
}

TEST(PushbroomCamera, ImageIsNotMirrored) {
  PushbroomSpec spec = oblique_view();
  spec.incidence_deg = 0.5;
  spec.track_azimuth_deg = 180;  // flying south: rows go south, so columns must go east
  const PushbroomCamera cam(spec);
  const Point2 c = cam.project(spec.target);
  const Point2 east = cam.project(spec.target + Eigen::Vector3d(10, 0, 0));
  const Point2 south = cam.project(spec.target + Eigen::Vector3d(0, -10, 0));
  EXPECT_GT(east.x - c.x, 19);
  EXPECT_GT(south.y - c.y, 19);
}

TEST(PushbroomCamera, RefusesImpossibleGeometry) {
  PushbroomSpec spec = oblique_view();
  spec.incidence_deg = 75;
  EXPECT_THROW(PushbroomCamera{spec}, Error);
  spec = oblique_view();
  spec.gsd_m = 0;
  EXPECT_THROW(PushbroomCamera{spec}, Error);
}

}  // namespace
}  // namespace diastereo::synth
