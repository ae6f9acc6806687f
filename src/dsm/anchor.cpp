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

DemCells::DemCells(const Grid& grid, const io::ReferenceDem& dem) {
  const io::CrsTransform to_lonlat(grid.crs(), "EPSG:4326");
  std::unordered_map<std::size_t, std::size_t> bin_of;  // DEM cell index → bin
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
      const auto [it, added] = bin_of.emplace(cell->index, bins_.size());
      if (added) bins_.push_back({cell->height, 0});
      ++bins_[it->second].total;
      members_.push_back({std::size_t(row) * grid.width + col, it->second});
    }
}

DemOffset DemCells::offset_of(const ImageF& dsm) const {
  std::vector<double> sum(bins_.size(), 0);
  std::vector<std::size_t> valid(bins_.size(), 0);
  for (const Member& m : members_) {
    const float h = dsm.values()[m.cell];
    if (std::isfinite(h)) sum[m.bin] += h, ++valid[m.bin];
  }
  std::vector<double> d;  // mean − DEM of every DEM cell at least half covered
  for (std::size_t b = 0; b < bins_.size(); ++b)
    if (valid[b] > 0 && 2 * valid[b] >= bins_[b].total)
      d.push_back(sum[b] / double(valid[b]) - bins_[b].dem);
  DemOffset out;
  out.cells = d.size();
  if (d.empty()) return out;
  out.offset_m = median(d);
  out.mad_m = scaled_mad(d);
  return out;
}

}  // namespace diastereo::dsm
