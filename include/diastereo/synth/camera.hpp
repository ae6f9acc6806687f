#pragma once
// The exact camera of a synthetic view: a pushbroom sensor on a straight orbit segment with
// constant attitude. The scene's projected frame (UTM easting, northing, ellipsoidal height) is
// treated as Cartesian; the generator keeps this function and fits an RPC to it.
//
// Rows are time: at row r the satellite is at S(t) = S_c + V·t with t = (r − r_c)·Δt, and the
// detector line images the scan plane through S(t) spanned by the boresight b and the
// cross-track axis u (normal n = b × u, fixed). Projection is closed-form: the time is where
// the point crosses the moving plane, t = (X − S_c)·n / (V·n); the column is the pinhole
// coordinate f·(d·u)/(d·b) of d = X − S(t) inside the plane.

#include <Eigen/Core>

#include "diastereo/core/geometry.hpp"

namespace diastereo::synth {

struct PushbroomSpec {
  Eigen::Vector3d target{0, 0, 0};  // scene point imaged at the image centre (E, N, h)
  double incidence_deg = 15;        // off-nadir angle seen from the target
  double azimuth_deg = 180;         // from the target towards the satellite, clockwise from north
  double track_azimuth_deg = 190;   // direction of flight (descending sun-synchronous ~190°)
  double altitude_m = 600e3;        // above the target
  double gsd_m = 0.5;               // ground sampling at the image centre, both axes
  int width = 512, height = 512;
};

struct Ray {
  Eigen::Vector3d origin, direction;  // direction has unit length, pointing to the ground
};

class PushbroomCamera {
 public:
  explicit PushbroomCamera(const PushbroomSpec& spec);
  const PushbroomSpec& spec() const { return spec_; }

  // (E, N, h) → (x, y) in our pixel-centre convention.
  Point2 project(const Eigen::Vector3d& enh) const;
  // The line of sight of pixel (x, y).
  Ray ray(const Point2& pixel) const;
  // Unit vector from the ground towards the satellite at the image centre.
  Eigen::Vector3d view_direction() const { return -boresight_; }

 private:
  PushbroomSpec spec_;
  Eigen::Vector3d centre_position_, velocity_, boresight_, cross_track_, normal_;
  double focal_px_ = 0, line_period_ = 0, centre_col_ = 0, centre_row_ = 0;
};

}  // namespace diastereo::synth
