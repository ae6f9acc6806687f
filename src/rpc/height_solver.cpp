#include "diastereo/rpc/height_solver.hpp"

#include <cmath>

namespace diastereo::rpc {
namespace {

// d(lon, lat)/dh along the left line of sight: the left image point is fixed, so
// J_ll · d(lon, lat)/dh + ∂(x, y)/∂h = 0.
bool line_of_sight_slope(const ProjectionJacobian& j, double& dlon_dh, double& dlat_dh) {
  const double det = j.dx_dlon * j.dy_dlat - j.dx_dlat * j.dy_dlon;
  if (!(std::abs(det) > 0) || !std::isfinite(det)) return false;
  dlon_dh = (-j.dx_dh * j.dy_dlat + j.dy_dh * j.dx_dlat) / det;
  dlat_dh = (-j.dy_dh * j.dx_dlon + j.dx_dh * j.dy_dlon) / det;
  return std::isfinite(dlon_dh) && std::isfinite(dlat_dh);
}

}  // namespace

HeightSolution solve_height(const RpcModel& left, const RpcModel& right, const Point2& p,
                            const Point2& q, const HeightStart& start,
                            const HeightSolverOptions& options) {
  HeightSolution out;
  LocalizeOptions localize_options;
  localize_options.start_lon = start.lon;
  localize_options.start_lat = start.lat;
  double h = start.h;
  for (int it = 1; it <= options.max_iterations; ++it) {
    const Localization ground = localize(left, p, h, localize_options);
    if (!ground.converged) return out;
    ProjectionJacobian jl, jr;
    project(left, {ground.lon, ground.lat, h}, &jl);
    const Point2 on_curve = project(right, {ground.lon, ground.lat, h}, &jr);
    double dlon_dh = 0, dlat_dh = 0;
    if (!line_of_sight_slope(jl, dlon_dh, dlat_dh) || !std::isfinite(on_curve.x)) return out;
    // Image motion in the right view per metre of height along the left line of sight.
    const double ax = jr.dx_dlon * dlon_dh + jr.dx_dlat * dlat_dh + jr.dx_dh;
    const double ay = jr.dy_dlon * dlon_dh + jr.dy_dlat * dlat_dh + jr.dy_dh;
    const double a2 = ax * ax + ay * ay;
    if (!(a2 > 1e-30)) return out;  // the two lines of sight are parallel: no height
    const double vx = q.x - on_curve.x, vy = q.y - on_curve.y;
    const double step = (vx * ax + vy * ay) / a2;
    if (!std::isfinite(step)) return out;
    h += step;
    // The next localization starts at the linear prediction: usually already converged.
    localize_options.start_lon = ground.lon + step * dlon_dh;
    localize_options.start_lat = ground.lat + step * dlat_dh;
    out.iterations = it;
    if (std::abs(step) < options.tolerance_m) {
      out.h = h;
      out.lon = localize_options.start_lon;
      out.lat = localize_options.start_lat;
      out.epipolar_error_px = std::hypot(vx - step * ax, vy - step * ay);
      out.converged = true;
      return out;
    }
  }
  return out;
}

}  // namespace diastereo::rpc
