#pragma once
// The georeferenced grid of a DSM: a north-up raster of cells in a projected CRS. Cell (col, row)
// covers [x_min + col·dx, x_min + (col+1)·dx) × (y_max − (row+1)·dy, y_max − row·dy], so its
// GDAL geotransform is (x_min, dx, 0, y_max, 0, −dy) (pixel-is-area, top-left corner) and its
// centre is (x_min + (col + ½)·dx, y_max − (row + ½)·dy).

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "diastereo/core/geometry.hpp"

namespace diastereo::dsm {

struct Grid {
  double x_min = 0;  // left edge
  double y_max = 0;  // top edge
  double dx = 0.5;   // cell width (> 0)
  double dy = 0.5;   // cell height (> 0); rows go south
  int width = 0;
  int height = 0;
  int epsg = 0;         // 0 when the CRS is not an EPSG code (then crs_wkt says what it is)
  std::string crs_wkt;  // optional; used when epsg == 0

  std::array<double, 6> geotransform() const { return {x_min, dx, 0.0, y_max, 0.0, -dy}; }
  Point2 cell_centre(int col, int row) const {
    return {x_min + (col + 0.5) * dx, y_max - (row + 0.5) * dy};
  }
  // The cell holding (x, y), as floor((x − x_min)/dx) and floor((y_max − y)/dy); may be outside.
  std::int64_t col_of(double x) const {
    return static_cast<std::int64_t>(std::floor((x - x_min) / dx));
  }
  std::int64_t row_of(double y) const {
    return static_cast<std::int64_t>(std::floor((y_max - y) / dy));
  }
  std::size_t cells() const { return static_cast<std::size_t>(width) * height; }
  // "EPSG:<code>", or the WKT: what PROJ and GDAL take.
  std::string crs() const { return epsg > 0 ? "EPSG:" + std::to_string(epsg) : crs_wkt; }
  double x_max() const { return x_min + width * dx; }
  double y_min() const { return y_max - height * dy; }
};

// The bounding box of a set of points; empty until a finite point is added.
struct Bounds {
  double x_min = std::numeric_limits<double>::infinity();
  double y_min = std::numeric_limits<double>::infinity();
  double x_max = -std::numeric_limits<double>::infinity();
  double y_max = -std::numeric_limits<double>::infinity();
  void add(double x, double y) {
    x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    y_min = std::min(y_min, y), y_max = std::max(y_max, y);
  }
  bool empty() const { return !(x_min <= x_max && y_min <= y_max); }
};

// s2p's rule for the grid of a cloud (docs/design/s2p-behaviour.md §6.1): x_min = ⌊xmin/r⌋·r,
// width = 1 + ⌊(xmax − x_min)/r⌋, y_max = ⌈ymax/r⌉·r, height = 1 − ⌊(ymin − y_max)/r⌋, so grids
// of different clouds at the same resolution share their cell edges. Error(Input) when empty.
Grid grid_for_points(const Bounds& points, double resolution, int epsg);

// A grid covering the given box, its edges moved outward to multiples of the resolution (s2p's
// roi_geojson rule). Error(Usage) for an empty box or a resolution <= 0.
Grid grid_for_box(const Bounds& box, double resolution, int epsg);

// The grid and CRS of an existing raster (e.g. the GT LiDAR DSM). Error(Input) when it has no
// geotransform, is rotated or not north-up, or has no CRS.
Grid grid_like(const std::filesystem::path& raster);

// {"origin": [x_min, y_max], "resolution": [dx, dy], "size": [w, h], "epsg", "geotransform",
//  "bounds": [x_min, y_min, x_max, y_max]}
nlohmann::json grid_json(const Grid& grid);

// Refuses grids we cannot hold: more than INT_MAX cells per side or 2^32 cells (Error(Usage)).
void check_grid_size(double width, double height);

}  // namespace diastereo::dsm
