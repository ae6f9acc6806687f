#include "diastereo/dsm/grid.hpp"

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::dsm {

void check_grid_size(double width, double height) {
  constexpr double kMaxCells = 4294967295.0;  // cell indices are 32-bit
  if (!(width >= 1 && height >= 1) || width > std::numeric_limits<int>::max() ||
      height > std::numeric_limits<int>::max() || width * height > kMaxCells)
    throw_usage_error("the DSM grid would be ", width, " x ", height,
                      " cells; give a coarser --resolution or smaller --bounds");
}

namespace {

void check_resolution(double resolution) {
  if (!(resolution > 0) || !std::isfinite(resolution))
    throw_usage_error("resolution must be a positive number, got ", resolution);
}

Grid make_grid(double x_min, double y_max, double resolution, double width, double height,
               int epsg) {
  check_grid_size(width, height);
  Grid grid;
  grid.x_min = x_min, grid.y_max = y_max, grid.dx = grid.dy = resolution;
  grid.width = static_cast<int>(width), grid.height = static_cast<int>(height);
  grid.epsg = epsg;
  return grid;
}

}  // namespace

Grid grid_for_points(const Bounds& points, double r, int epsg) {
  check_resolution(r);
  if (points.empty()) throw_input_error("no finite point to define the DSM grid");
  const double x_off = std::floor(points.x_min / r) * r;
  const double y_off = std::ceil(points.y_max / r) * r;
  const double width = 1 + std::floor((points.x_max - x_off) / r);
  const double height = 1 - std::floor((points.y_min - y_off) / r);
  return make_grid(x_off, y_off, r, width, height, epsg);
}

Grid grid_for_box(const Bounds& box, double r, int epsg) {
  check_resolution(r);
  if (box.empty() || !(box.x_max > box.x_min) || !(box.y_max > box.y_min))
    throw_usage_error("bounds must be XMIN YMIN XMAX YMAX with XMIN < XMAX and YMIN < YMAX");
  const double x0 = std::floor(box.x_min / r), x1 = std::ceil(box.x_max / r);
  const double y0 = std::floor(box.y_min / r), y1 = std::ceil(box.y_max / r);
  return make_grid(x0 * r, y1 * r, r, x1 - x0, y1 - y0, epsg);
}

Grid grid_like(const std::filesystem::path& raster) {
  const io::RasterInfo info = io::raster_info(raster);
  const std::string where = raster.string() + ": cannot use it as the DSM grid: ";
  if (!info.geotransform) throw_input_error(where, "it has no geotransform");
  const std::array<double, 6>& gt = *info.geotransform;
  if (gt[2] != 0 || gt[4] != 0) throw_input_error(where, "its geotransform is rotated");
  if (!(gt[1] > 0) || !(gt[5] < 0))
    throw_input_error(where, "it is not north-up (pixel size ", gt[1], " x ", gt[5], ")");
  if (info.crs_wkt.empty()) throw_input_error(where, "it has no CRS");
  Grid grid;
  grid.x_min = gt[0], grid.y_max = gt[3], grid.dx = gt[1], grid.dy = -gt[5];
  grid.width = info.width, grid.height = info.height;
  grid.epsg = info.epsg.value_or(0);
  grid.crs_wkt = info.crs_wkt;
  return grid;
}

nlohmann::json grid_json(const Grid& g) {
  nlohmann::json doc = {
      {"origin", {g.x_min, g.y_max}},     {"resolution", {g.dx, g.dy}},
      {"size", {g.width, g.height}},      {"epsg", g.epsg},
      {"geotransform", g.geotransform()}, {"bounds", {g.x_min, g.y_min(), g.x_max(), g.y_max}}};
  if (g.epsg == 0) doc["crs_wkt"] = g.crs_wkt;
  return doc;
}

}  // namespace diastereo::dsm
