#include "diastereo/rpc/summary.hpp"

#include <cmath>
#include <numbers>

#include "diastereo/core/error.hpp"

namespace diastereo::rpc {

ImageDomain image_domain(const RpcModel& m) {
  ImageDomain d;
  if (m.image_size) {
    d = {-0.5, -0.5, (*m.image_size)[0] - 0.5, (*m.image_size)[1] - 0.5, true};
  } else {
    const double sx = std::abs(m.col_scale), sy = std::abs(m.row_scale);
    d = {m.col_offset - sx, m.row_offset - sy, m.col_offset + sx, m.row_offset + sy, false};
  }
  return d;
}

std::vector<GeoPoint> footprint(const RpcModel& model, double h) {
  const ImageDomain d = image_domain(model);
  const Point2 corners[] = {{d.x_min, d.y_min}, {d.x_max, d.y_min}, {d.x_max, d.y_max},
                            {d.x_min, d.y_max}};
  std::vector<GeoPoint> out;
  for (const Point2& c : corners) {
    const Localization g = localize(model, c, h);
    if (!g.converged)
      throw_input_error("RPC localization of image corner (", c.x, ", ", c.y, ") at height ", h,
                        " m did not converge (residual ", g.residual_px, " px)");
    out.push_back({g.lon, g.lat, h});
  }
  return out;
}

double local_ground_distance(double lon1, double lat1, double lon2, double lat2, double h) {
  constexpr double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2 - f);
  constexpr double rad = std::numbers::pi / 180.0;
  const double lat = 0.5 * (lat1 + lat2) * rad;
  const double w = 1.0 - e2 * std::sin(lat) * std::sin(lat);
  const double prime_vertical = a / std::sqrt(w), meridional = a * (1 - e2) / (w * std::sqrt(w));
  const double east = (lon2 - lon1) * rad * (prime_vertical + h) * std::cos(lat);
  const double north = (lat2 - lat1) * rad * (meridional + h);
  return std::hypot(east, north);
}

GroundSampling ground_sampling_distance(const RpcModel& model, double h) {
  const ImageDomain d = image_domain(model);
  const Point2 c{0.5 * (d.x_min + d.x_max), 0.5 * (d.y_min + d.y_max)};
  const Localization o = localize(model, c, h);
  const Localization x = localize(model, {c.x + 1, c.y}, h);
  const Localization y = localize(model, {c.x, c.y + 1}, h);
  if (!o.converged || !x.converged || !y.converged)
    throw_input_error("RPC localization at the image centre did not converge at height ", h, " m");
  return {local_ground_distance(o.lon, o.lat, x.lon, x.lat, h),
          local_ground_distance(o.lon, o.lat, y.lon, y.lat, h)};
}

}  // namespace diastereo::rpc
