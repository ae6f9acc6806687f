#include "diastereo/core/homography.hpp"

#include <Eigen/LU>
#include <cmath>

#include "diastereo/core/error.hpp"

namespace diastereo {

Homography::Homography(const Eigen::Matrix3d& m) : m_(m) {
  if (!m_.allFinite()) throw_input_error("homography has non-finite entries");
}

Homography Homography::from_row_major(const std::array<double, 9>& v) {
  Eigen::Matrix3d m;
  m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return Homography(m);
}

Homography Homography::translation(double tx, double ty) {
  return from_row_major({1, 0, tx, 0, 1, ty, 0, 0, 1});
}

Homography Homography::scaling(double sx, double sy) {
  return from_row_major({sx, 0, 0, 0, sy, 0, 0, 0, 1});
}

std::array<double, 9> Homography::row_major() const {
  std::array<double, 9> v{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v[r * 3 + c] = m_(r, c);
  return v;
}

Point2 Homography::apply(const Point2& p) const {
  const double w = m_(2, 0) * p.x + m_(2, 1) * p.y + m_(2, 2);
  if (w == 0.0 || !std::isfinite(w))
    throw_input_error("homography maps point (", p.x, ", ", p.y, ") to infinity");
  return {(m_(0, 0) * p.x + m_(0, 1) * p.y + m_(0, 2)) / w,
          (m_(1, 0) * p.x + m_(1, 1) * p.y + m_(1, 2)) / w};
}

std::vector<Point2> Homography::apply(std::span<const Point2> points) const {
  std::vector<Point2> out;
  out.reserve(points.size());
  for (const Point2& p : points) out.push_back(apply(p));
  return out;
}

Homography Homography::inverse() const {
  Eigen::FullPivLU<Eigen::Matrix3d> lu(m_);
  // Relative to the matrix scale: a rectifying homography has entries of very different sizes.
  if (!lu.isInvertible() || std::abs(lu.determinant()) < 1e-300)
    throw_input_error("homography is singular and cannot be inverted");
  return Homography(lu.inverse());
}

bool Homography::is_affine(double tolerance) const {
  return std::abs(m_(2, 0)) <= tolerance && std::abs(m_(2, 1)) <= tolerance &&
         std::abs(m_(2, 2) - 1.0) <= tolerance;
}

}  // namespace diastereo
