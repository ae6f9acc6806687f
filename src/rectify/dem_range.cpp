#include "diastereo/rectify/dem_range.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::rectify {

std::pair<double, double> dem_altitude_range(const std::filesystem::path& dem,
                                             const rpc::RpcModel& left, const Box& roi,
                                             double margin_m) {
  const io::RasterInfo info = io::raster_info(dem);
  if (!info.geotransform || info.crs_wkt.empty())
    throw_input_error(dem.string(),
                      ": the DEM has no georeferencing (geotransform and CRS needed)");
  const auto& gt = *info.geotransform;
  if (gt[2] != 0 || gt[4] != 0)
    throw_input_error(dem.string(), ": rotated DEM grids are not supported");
  const io::CrsTransform to_dem("EPSG:4326", info.crs_wkt);
  double c0 = 1e300, r0 = 1e300, c1 = -1e300, r1 = -1e300;
  for (double h : {left.min_altitude(), left.max_altitude()})
    for (const Point2 p :
         {Point2{roi.x, roi.y}, Point2{roi.x + roi.width, roi.y}, Point2{roi.x, roi.y + roi.height},
          Point2{roi.x + roi.width, roi.y + roi.height}}) {
      const rpc::Localization g = rpc::localize(left, p, h);
      if (!g.converged) continue;
      double x = g.lon, y = g.lat;
      if (!to_dem.forward(x, y)) continue;
      const double col = (x - gt[0]) / gt[1], row = (y - gt[3]) / gt[5];
      c0 = std::min(c0, col), c1 = std::max(c1, col), r0 = std::min(r0, row),
      r1 = std::max(r1, row);
    }
  const int x0 = std::max(0, static_cast<int>(std::floor(c0)) - 1),
            y0 = std::max(0, static_cast<int>(std::floor(r0)) - 1);
  const int x1 = std::min(info.width, static_cast<int>(std::ceil(c1)) + 2);
  const int y1 = std::min(info.height, static_cast<int>(std::ceil(r1)) + 2);
  if (x1 <= x0 || y1 <= y0) throw_input_error(dem.string(), ": the DEM does not cover the ROI");
  io::ReadOptions read;
  read.bands = {1};
  read.window = Window{x0, y0, x1 - x0, y1 - y0};
  const ImageF heights = io::read_raster(dem, read);
  double lo = 1e300, hi = -1e300;
  for (float v : heights.values())
    if (std::isfinite(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  if (hi < lo) throw_input_error(dem.string(), ": no valid DEM height over the ROI");
  return {lo - margin_m, hi + margin_m};
}

}  // namespace diastereo::rectify
