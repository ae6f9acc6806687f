#include "epipolar_grid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "diastereo/core/error.hpp"

namespace diastereo::triangulate::detail {
namespace {

// Chebyshev nodes of the first kind on [−1, 1]: the cubic through them is close to the best
// uniform approximation over the whole interval.
constexpr std::array<double, 4> kT = {-0.9238795325112867, -0.3826834323650898, 0.3826834323650898,
                                      0.9238795325112867};

// Coefficients c0..c3 of the cubic through (kT[k], values[k]) (Newton's divided differences,
// expanded to monomials).
std::array<double, 4> cubic_through(const std::array<double, 4>& f) {
  const double x0 = kT[0], x1 = kT[1], x2 = kT[2];
  const double d01 = (f[1] - f[0]) / (kT[1] - kT[0]), d12 = (f[2] - f[1]) / (kT[2] - kT[1]);
  const double d23 = (f[3] - f[2]) / (kT[3] - kT[2]);
  const double d012 = (d12 - d01) / (kT[2] - kT[0]), d123 = (d23 - d12) / (kT[3] - kT[1]);
  const double d0123 = (d123 - d012) / (kT[3] - kT[0]);
  // f0 + d01 (t−x0) + d012 (t−x0)(t−x1) + d0123 (t−x0)(t−x1)(t−x2)
  return {f[0] - d01 * x0 + d012 * x0 * x1 - d0123 * x0 * x1 * x2,
          d01 - d012 * (x0 + x1) + d0123 * (x0 * x1 + x0 * x2 + x1 * x2),
          d012 - d0123 * (x0 + x1 + x2), d0123};
}

std::vector<double> node_positions(int size, int spacing) {
  std::vector<double> p;
  for (int x = 0; x < size - 1; x += spacing) p.push_back(x);
  p.push_back(std::max(0, size - 1));
  if (p.size() == 1) p.push_back(p[0] + 1);  // a one-pixel grid still needs two nodes
  return p;
}

double eval(const std::array<double, 4>& c, double t) {
  return c[0] + t * (c[1] + t * (c[2] + t * c[3]));
}
double slope(const std::array<double, 4>& c, double t) {
  return c[1] + t * (2 * c[2] + t * 3 * c[3]);
}

}  // namespace

EpipolarGrid::EpipolarGrid(const PairGeometry& g, int width, int height, double h_lo, double h_hi,
                           int epsg, int threads)
    : lo_(h_lo),
      hi_(h_hi),
      node_u_(node_positions(width, kSpacing)),
      node_v_(node_positions(height, kSpacing)) {
  nodes_x_ = static_cast<int>(node_u_.size());
  nodes_y_ = static_cast<int>(node_v_.size());
  nodes_.resize(std::size_t(nodes_x_) * nodes_y_);
  const Homography left_inverse = g.h_left.inverse();
#pragma omp parallel num_threads(threads)
  {
    const io::CrsTransform to_crs("EPSG:4326", "EPSG:" + std::to_string(epsg));  // one per thread
#pragma omp for schedule(dynamic)
    for (int j = 0; j < nodes_y_; ++j)
      for (int i = 0; i < nodes_x_; ++i)
        nodes_[std::size_t(j) * nodes_x_ + i] =
            exact_node(g, left_inverse, node_u_[i], node_v_[j], to_crs);
  }
}

EpipolarGrid::Node EpipolarGrid::exact_node(const PairGeometry& g, const Homography& left_inverse,
                                            double u, double v,
                                            const io::CrsTransform& to_crs) const {
  Node node;
  Point2 p;
  try {
    p = left_inverse.apply({u, v});
  } catch (const Error&) {  // on the line the homography sends to infinity: no node
    return node;
  }
  std::array<double, 4> xr{}, yr{}, e{}, n{};
  for (int k = 0; k < 4; ++k) {
    const double h = 0.5 * (lo_ + hi_) + 0.5 * (hi_ - lo_) * kT[k];
    const rpc::Localization ground = rpc::localize(g.left_rpc, p, h);
    if (!ground.converged) return node;
    const Point2 q = rpc::project(g.right_rpc, {ground.lon, ground.lat, h});
    double x = ground.lon, y = ground.lat;
    if (!std::isfinite(q.x) || !to_crs.forward(x, y)) return node;
    xr[k] = q.x, yr[k] = q.y, e[k] = x, n[k] = y;
  }
  node = {cubic_through(xr), cubic_through(yr), cubic_through(e), cubic_through(n), true};
  return node;
}

std::optional<CurvePoint> EpipolarGrid::solve(int u, int v, const Point2& q,
                                              double tolerance_m) const {
  const int i = std::min(int(u / kSpacing), nodes_x_ - 2);
  const int j = std::min(int(v / kSpacing), nodes_y_ - 2);
  const Node* c[4] = {&node(i, j), &node(i + 1, j), &node(i, j + 1), &node(i + 1, j + 1)};
  if (!(c[0]->valid && c[1]->valid && c[2]->valid && c[3]->valid)) return std::nullopt;
  const double fx = (u - node_u_[i]) / (node_u_[i + 1] - node_u_[i]);
  const double fy = (v - node_v_[j]) / (node_v_[j + 1] - node_v_[j]);
  const double w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
  Cubic xr{}, yr{};
  for (int k = 0; k < 4; ++k)
    for (int m = 0; m < 4; ++m) xr[m] += w[k] * c[k]->xr[m], yr[m] += w[k] * c[k]->yr[m];
  // Start from the chord of the curve, then Gauss-Newton on |P(t) − q|².
  const double half = 0.5 * (hi_ - lo_);
  double t = ((q.x - xr[0]) * xr[1] + (q.y - yr[0]) * yr[1]) / (xr[1] * xr[1] + yr[1] * yr[1]);
  for (int it = 0; it < 8; ++it) {
    const double rx = eval(xr, t) - q.x, ry = eval(yr, t) - q.y;
    const double sx = slope(xr, t), sy = slope(yr, t);
    const double step = (rx * sx + ry * sy) / (sx * sx + sy * sy);
    if (!std::isfinite(step)) return std::nullopt;
    t -= step;
    if (std::abs(step) * half < 0.1 * tolerance_m) break;
  }
  if (!(std::abs(t) <= 1.0)) return std::nullopt;  // beyond the lattice's heights: exact solver
  Cubic e{}, n{};
  for (int k = 0; k < 4; ++k)
    for (int m = 0; m < 4; ++m) e[m] += w[k] * c[k]->e[m], n[m] += w[k] * c[k]->n[m];
  const double error = std::hypot(eval(xr, t) - q.x, eval(yr, t) - q.y);
  return CurvePoint{0.5 * (lo_ + hi_) + half * t, eval(e, t), eval(n, t), error};
}

}  // namespace diastereo::triangulate::detail
