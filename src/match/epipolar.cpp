#include "diastereo/match/epipolar.hpp"

#include <Eigen/Core>
#include <Eigen/SVD>
#include <cmath>

#include "diastereo/core/error.hpp"

namespace diastereo::match {

Matches rpc_virtual_matches(const rpc::RpcModel& left, const rpc::RpcModel& right, const Box& roi,
                            double h_min, double h_max, int n) {
  if (n < 2) throw_usage_error("virtual matches need at least 2 points per axis, got ", n);
  if (!(roi.width > 0 && roi.height > 0)) throw_usage_error("virtual-match ROI is empty");
  if (!(h_max >= h_min)) throw_usage_error("altitude range [", h_min, ", ", h_max, "] is inverted");
  Matches out;
  out.reserve(static_cast<std::size_t>(n) * n * n);
  for (int k = 0; k < n; ++k) {
    const double h = h_min + (h_max - h_min) * k / (n - 1);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Point2 p{roi.x + (i + 0.5) * roi.width / n, roi.y + (j + 0.5) * roi.height / n};
        const rpc::Localization g = rpc::localize(left, p, h);
        if (!g.converged) continue;
        const Point2 l = rpc::project(left, {g.lon, g.lat, h});
        const Point2 r = rpc::project(right, {g.lon, g.lat, h});
        if (std::isfinite(r.x) && std::isfinite(r.y)) out.push_back({l, r, 0.0});
      }
  }
  return out;
}

AffineFundamental fit_affine_fundamental(std::span<const Match> matches) {
  if (matches.size() < 4)
    throw_input_error("affine fundamental matrix needs at least 4 matches, got ", matches.size());
  // Rows X = (x2, y2, x1, y1), centred; N = right singular vector of the smallest value.
  Eigen::MatrixXd X(matches.size(), 4);
  for (std::size_t i = 0; i < matches.size(); ++i)
    X.row(static_cast<Eigen::Index>(i)) << matches[i].right.x, matches[i].right.y,
        matches[i].left.x, matches[i].left.y;
  const Eigen::RowVector4d mean = X.colwise().mean();
  X.rowwise() -= mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeFullV);
  Eigen::Vector4d N = svd.matrixV().col(3);
  const Eigen::Vector4d s = svd.singularValues();
  if (!(s(2) > 0) || s(3) > 0.5 * s(2))
    throw_input_error(
        "matches do not determine an affine epipolar geometry (degenerate configuration)");
  if (N(3) < 0 || (N(3) == 0 && N(2) < 0)) N = -N;
  AffineFundamental f{N(0), N(1), N(2), N(3), -N.dot(mean.transpose())};
  if (std::hypot(f.a, f.b) == 0 || std::hypot(f.c, f.d) == 0)
    throw_input_error(
        "matches give a degenerate affine fundamental matrix (one image's term vanishes)");
  return f;
}

double epipolar_distance(const AffineFundamental& f, const Match& m) {
  const double value = f.a * m.right.x + f.b * m.right.y + f.c * m.left.x + f.d * m.left.y + f.e;
  return std::abs(value) / std::hypot(f.a, f.b);
}

}  // namespace diastereo::match
