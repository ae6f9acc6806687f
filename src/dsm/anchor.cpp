#include "diastereo/dsm/anchor.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/core/statistics.hpp"
#include "diastereo/io/crs.hpp"

namespace diastereo::dsm {

io::ReferenceDem dem_over_grid(const io::DemSource& dem, const Grid& grid) {
  const io::CrsTransform to_lonlat(grid.crs(), "EPSG:4326");
  io::GeoBox box{1e300, 1e300, -1e300, -1e300};
  for (double x : {grid.x_min, grid.x_max()})
    for (double y : {grid.y_min(), grid.y_max}) {
      double lon = x, lat = y;
      if (!to_lonlat.forward(lon, lat)) continue;
      box.lon_min = std::min(box.lon_min, lon), box.lon_max = std::max(box.lon_max, lon);
      box.lat_min = std::min(box.lat_min, lat), box.lat_max = std::max(box.lat_max, lat);
    }
  if (box.lon_max < box.lon_min)
    throw_input_error(dem.file.string(), ": the DSM grid cannot be placed in longitude/latitude");
  const double dx = 0.05 * (box.lon_max - box.lon_min), dy = 0.05 * (box.lat_max - box.lat_min);
  return io::ReferenceDem(dem,
                          {box.lon_min - dx, box.lat_min - dy, box.lon_max + dx, box.lat_max + dy});
}

DemOffset offset_to_dem(const ImageF& dsm, const Grid& grid, const io::ReferenceDem& dem) {
  struct Bin {
    double sum = 0, dem = 0;
    std::size_t valid = 0, total = 0;
  };
  const io::CrsTransform to_lonlat(grid.crs(), "EPSG:4326");
  std::unordered_map<std::size_t, Bin> bins;
  // At most about 4 M cells compared: a lattice of the grid beyond that (the DEM's cells are
  // tens of grid cells wide, each still sees hundreds).
  const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(grid.cells()) / 4e6))));
  for (int row = 0; row < grid.height; row += step)
    for (int col = 0; col < grid.width; col += step) {
      const Point2 c = grid.cell_centre(col, row);
      double lon = c.x, lat = c.y;
      if (!to_lonlat.forward(lon, lat)) continue;
      const auto cell = dem.cell(lon, lat);
      if (!cell || !std::isfinite(cell->height)) continue;
      Bin& bin = bins[cell->index];
      bin.dem = cell->height;
      ++bin.total;
      const float h = dsm(col, row);
      if (std::isfinite(h)) bin.sum += h, ++bin.valid;
    }
  std::vector<std::pair<std::size_t, double>> differences;  // by DEM cell, for a fixed order
  for (const auto& [index, bin] : bins)
    if (bin.valid > 0 && 2 * bin.valid >= bin.total)
      differences.push_back({index, bin.sum / double(bin.valid) - bin.dem});
  DemOffset out;
  out.cells = differences.size();
  if (differences.empty()) return out;
  std::sort(differences.begin(), differences.end());
  std::vector<double> d;
  for (const auto& [index, v] : differences) d.push_back(v);
  out.offset_m = median(d);
  out.mad_m = scaled_mad(d);
  return out;
}

}  // namespace diastereo::dsm
