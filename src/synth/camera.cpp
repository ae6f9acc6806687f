#include "diastereo/synth/camera.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "diastereo/core/error.hpp"

namespace diastereo::synth {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kOrbitalSpeed = 7000.0;  // m/s; only sets the time scale of rows

Eigen::Vector3d horizontal(double azimuth_deg) {
  return {std::sin(azimuth_deg * kDeg), std::cos(azimuth_deg * kDeg), 0.0};
}

void check_spec(const PushbroomSpec& s) {
  if (!(s.incidence_deg >= 0 && s.incidence_deg < 60))
    throw_usage_error("view incidence ", s.incidence_deg, "° out of range: expected 0 to 60°");
  if (!(s.altitude_m > 1000))
    throw_usage_error("satellite altitude must exceed 1 km, got ", s.altitude_m);
  if (!(s.gsd_m > 0)) throw_usage_error("view GSD must be positive, got ", s.gsd_m);
  if (s.width < 1 || s.height < 1) throw_usage_error("view size must be at least 1×1 pixel");
}

}  // namespace

PushbroomCamera::PushbroomCamera(const PushbroomSpec& spec) : spec_(spec) {
  check_spec(spec);
  const double inc = spec.incidence_deg * kDeg;
  const Eigen::Vector3d to_satellite =
      std::sin(inc) * horizontal(spec.azimuth_deg) + Eigen::Vector3d(0, 0, std::cos(inc));
  const double range = spec.altitude_m / std::cos(inc);
  centre_position_ = spec.target + range * to_satellite;
  boresight_ = -to_satellite;
  velocity_ = kOrbitalSpeed * horizontal(spec.track_azimuth_deg);

  cross_track_ = boresight_.cross(velocity_).normalized();
  if (cross_track_.norm() < 0.5)
    throw_usage_error("view looks along its flight direction: change incidence or azimuth");
  // Columns must not mirror the ground: (u, V) must turn like (east, south) on a map.
  const double turn = cross_track_.x() * velocity_.y() - cross_track_.y() * velocity_.x();
  if (turn > 0) cross_track_ = -cross_track_;
  normal_ = boresight_.cross(cross_track_).normalized();

  // Both axes sample the level ground at the target every gsd metres. Across: a ground step g
  // along u's horizontal direction changes d·u by g·|u_h|, so f = range / (gsd·|u_h|). Along:
  // the scan plane's ground trace moves by (V·n)·Δt / |n_h| on level ground.
  const double u_h = std::hypot(cross_track_.x(), cross_track_.y());
  if (u_h < 1e-3) throw_usage_error("view geometry is degenerate (detector line vertical)");
  focal_px_ = range / (spec.gsd_m * u_h);
  const double n_h = std::hypot(normal_.x(), normal_.y());
  const double sweep = velocity_.dot(normal_);
  if (std::abs(sweep) < 1e-6 || n_h < 1e-6)
    throw_usage_error("view geometry is degenerate (scan plane parallel to the flight)");
  line_period_ = spec.gsd_m * n_h / sweep;
  centre_col_ = 0.5 * spec.width - 0.5;
  centre_row_ = 0.5 * spec.height - 0.5;
}

Point2 PushbroomCamera::project(const Eigen::Vector3d& x) const {
  const double t = (x - centre_position_).dot(normal_) / velocity_.dot(normal_);
  const Eigen::Vector3d d = x - (centre_position_ + velocity_ * t);
  return {centre_col_ + focal_px_ * d.dot(cross_track_) / d.dot(boresight_),
          centre_row_ + t / line_period_};
}

Ray PushbroomCamera::ray(const Point2& pixel) const {
  const double t = (pixel.y - centre_row_) * line_period_;
  const Eigen::Vector3d origin = centre_position_ + velocity_ * t;
  const Eigen::Vector3d direction =
      (boresight_ + (pixel.x - centre_col_) / focal_px_ * cross_track_).normalized();
  return {origin, direction};
}

}  // namespace diastereo::synth
