#include "diastereo/eval/grid.hpp"

#include <cmath>
#include <fstream>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::eval {
namespace fs = std::filesystem;

Point2 Grid::cell_centre(double col, double row) const {
  const auto& g = geotransform;
  const double c = col + 0.5, r = row + 0.5;
  return {g[0] + c * g[1] + r * g[2], g[3] + c * g[4] + r * g[5]};
}

Point2 Grid::to_pixel(double x, double y) const {
  const auto& g = geotransform;
  const double det = g[1] * g[5] - g[2] * g[4];
  const double dx = x - g[0], dy = y - g[3];
  const double c = (g[5] * dx - g[2] * dy) / det, r = (-g[4] * dx + g[1] * dy) / det;
  return {c - 0.5, r - 0.5};
}

bool Grid::same_as(const Grid& other) const {
  if (width != other.width || height != other.height) return false;
  if (epsg && other.epsg) {
    if (*epsg != *other.epsg) return false;
  } else if (crs != other.crs) {
    return false;
  }
  const double cell = std::max(std::abs(geotransform[1]), std::abs(geotransform[5]));
  for (int i = 0; i < 6; ++i)
    if (std::abs(geotransform[i] - other.geotransform[i]) > 1e-9 * std::max(cell, 1.0))
      return false;
  return true;
}

Grid read_grid(const fs::path& path, std::optional<int> fallback_epsg) {
  const io::RasterInfo info = io::raster_info(path);
  if (!info.geotransform)
    throw_input_error(path.string(), ": the raster has no geotransform (georeferencing)");
  Grid g;
  g.width = info.width, g.height = info.height, g.geotransform = *info.geotransform;
  if (info.epsg) {
    g.epsg = info.epsg, g.crs = "EPSG:" + std::to_string(*info.epsg);
  } else if (!info.crs_wkt.empty()) {
    g.crs = info.crs_wkt;
  } else if (fallback_epsg) {
    g.epsg = fallback_epsg, g.crs = "EPSG:" + std::to_string(*fallback_epsg);
  } else {
    throw_input_error(path.string(), ": the raster has a geotransform but no CRS");
  }
  return g;
}

Grid grid_from_dfc_txt(const fs::path& txt, int epsg) {
  std::ifstream in(txt);
  if (!in) throw_input_error(txt.string(), ": cannot read the DFC georeferencing file");
  std::vector<double> v;
  for (double x; in >> x;) v.push_back(x);
  if (v.size() != 4 || !in.eof())
    throw_input_error(txt.string(),
                      ": expected 4 numbers (easting, northing of the lower-left corner, size, "
                      "GSD), found ",
                      v.size(), in.eof() ? "" : " and text that is not a number");
  const double xoff = v[0], yoff = v[1], size = v[2], res = v[3];
  if (!(res > 0) || !(size >= 1) || size != std::floor(size) || !std::isfinite(xoff + yoff))
    throw_input_error(txt.string(), ": size must be a positive integer and GSD positive, got size ",
                      size, ", GSD ", res);
  const bool utm = (epsg >= 32601 && epsg <= 32660) || (epsg >= 32701 && epsg <= 32760);
  if (utm && (xoff < 100000 || xoff > 900000))
    throw_input_error(txt.string(), ": easting ", xoff,
                      " is not a plausible UTM easting for EPSG:", epsg,
                      " (expected 100000 to 900000)");
  Grid g;
  g.width = g.height = static_cast<int>(size);
  g.geotransform = {xoff, res, 0, yoff + size * res, 0, -res};
  g.epsg = epsg, g.crs = "EPSG:" + std::to_string(epsg);
  return g;
}

std::optional<int> dfc_city_epsg(const std::string& file_name) {
  if (file_name.rfind("JAX", 0) == 0) return 32617;
  if (file_name.rfind("OMA", 0) == 0) return 32615;
  return std::nullopt;
}

std::string dfc_aoi(const std::string& file_name) {
  const auto first = file_name.find('_');
  if (first == std::string::npos) return {};
  const auto second = file_name.find('_', first + 1);
  if (second == std::string::npos) return {};
  return file_name.substr(0, second);
}

}  // namespace diastereo::eval
