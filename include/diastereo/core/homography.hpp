#pragma once
// Plane projective transforms (docs/architecture.md §3): 3×3, row-major, acting on column vectors
// (x, y, 1). H_left / H_right map full source-image coordinates to rectified coordinates, and
// a rectified image is out(p) = in(H⁻¹ p). `a * b` applies b first, then a.

#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "diastereo/core/geometry.hpp"

namespace diastereo {

class Homography {
 public:
  Homography() : m_(Eigen::Matrix3d::Identity()) {}
  explicit Homography(const Eigen::Matrix3d& m);
  static Homography from_row_major(const std::array<double, 9>& values);
  static Homography translation(double tx, double ty);
  static Homography scaling(double sx, double sy);

  const Eigen::Matrix3d& matrix() const { return m_; }
  std::array<double, 9> row_major() const;
  double operator()(int row, int col) const { return m_(row, col); }

  // Throws Error(Input) when the point maps to infinity (on the line sent to infinity).
  Point2 apply(const Point2& p) const;
  std::vector<Point2> apply(std::span<const Point2> points) const;

  // Throws Error(Input) when the matrix is singular.
  Homography inverse() const;
  Homography operator*(const Homography& rhs) const { return Homography(m_ * rhs.m_); }

  // True when the bottom row is (0, 0, 1): an affine map, as rectifying similarities are.
  bool is_affine(double tolerance = 1e-12) const;

 private:
  Eigen::Matrix3d m_;
};

}  // namespace diastereo
