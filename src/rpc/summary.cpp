#include "diastereo/rpc/summary.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/json.hpp"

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
  const Point2 corners[] = {
      {d.x_min, d.y_min}, {d.x_max, d.y_min}, {d.x_max, d.y_max}, {d.x_min, d.y_max}};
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

nlohmann::json footprint_geojson(const RpcModel& model, double h) {
  nlohmann::json ring = nlohmann::json::array();
  for (const GeoPoint& p : footprint(model, h)) ring.push_back({p.lon, p.lat});
  ring.push_back(ring.front());
  return {{"type", "Feature"},
          {"properties", {{"height_m", h}}},
          {"geometry", {{"type", "Polygon"}, {"coordinates", nlohmann::json::array({ring})}}}};
}

nlohmann::json summary_json(const RpcModel& m, const std::string& file) {
  using nlohmann::json;
  const ImageDomain d = image_domain(m);
  json out = {{"file", file},
              {"format", m.format},
              {"sensor", m.sensor.empty() ? json() : json(m.sensor)},
              {"altitude_range_m", {m.min_altitude(), m.max_altitude()}},
              {"has_inverse_coefficients", m.inverse.has_value()},
              {"image_domain",
               {{"x_min", d.x_min},
                {"y_min", d.y_min},
                {"x_max", d.x_max},
                {"y_max", d.y_max},
                {"from_image_size", d.from_image_size}}},
              {"rpc", to_json(m)["rpc"]}};
  if (m.image_size) out["image_size"] = *m.image_size;
  out["crop_offset"] =
      m.crop_offset
          ? json{{"x", (*m.crop_offset)[0]},
                 {"y", (*m.crop_offset)[1]},
                 {"meaning",
                  "the image is a crop of the product the RPC describes (its geotransform is a "
                  "pure pixel offset, the CNES convention): the model is shifted by this origin"}}
          : json(nullptr);
  out["correction"] = m.correction ? json{{"dx_px", m.correction->dx_px},
                                          {"dy_px", m.correction->dy_px},
                                          {"reference", m.correction->reference}}
                                   : json(nullptr);
  try {
    const GroundSampling gsd = ground_sampling_distance(m, m.alt_offset);
    out["gsd_m"] = {
        {"along_x", gsd.along_x_m}, {"along_y", gsd.along_y_m}, {"height_m", m.alt_offset}};
  } catch (const Error&) {
    out["gsd_m"] = nullptr;  // localization failed at the centre: report, do not abort
  }
  return out;
}

nlohmann::json projection_json(const RpcModel& m, double lon, double lat, double h) {
  const Point2 p = project(m, {lon, lat, h});
  return {{"lon", lon}, {"lat", lat}, {"h", h}, {"x", p.x}, {"y", p.y}};
}

nlohmann::json localization_json(const RpcModel& m, double x, double y, double h) {
  const Localization g = localize(m, {x, y}, h);
  return {{"x", x},
          {"y", y},
          {"h", h},
          {"lon", g.lon},
          {"lat", g.lat},
          {"converged", g.converged},
          {"iterations", g.iterations},
          {"residual_px", g.residual_px}};
}

io::GeoBox ground_box(const RpcModel& model, const Box& region) {
  io::GeoBox box{1e300, 1e300, -1e300, -1e300};
  constexpr int kSteps = 4;
  for (double h : {model.min_altitude(), model.max_altitude()})
    for (int i = 0; i <= kSteps; ++i)
      for (int j = 0; j <= kSteps; ++j) {
        const Point2 p{region.x + region.width * i / kSteps, region.y + region.height * j / kSteps};
        const Localization g = localize(model, p, h);
        if (!g.converged || !std::isfinite(g.lon) || !std::isfinite(g.lat)) continue;
        box.lon_min = std::min(box.lon_min, g.lon), box.lon_max = std::max(box.lon_max, g.lon);
        box.lat_min = std::min(box.lat_min, g.lat), box.lat_max = std::max(box.lat_max, g.lat);
      }
  if (box.lon_max < box.lon_min)
    throw_input_error("the RPC cannot localize the region: no ground box for the DEM");
  return box;
}

io::ReferenceDem dem_under(const io::DemSource& dem, const RpcModel& model, const Box& region) {
  io::GeoBox box = ground_box(model, region);
  const double dx = 0.05 * (box.lon_max - box.lon_min), dy = 0.05 * (box.lat_max - box.lat_min);
  box = {box.lon_min - dx, box.lat_min - dy, box.lon_max + dx, box.lat_max + dy};
  return io::ReferenceDem(dem, box);
}

}  // namespace diastereo::rpc
