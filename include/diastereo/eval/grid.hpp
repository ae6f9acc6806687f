#pragma once
// A georeferenced raster grid (size, GDAL geotransform, CRS) and the DSMs that live on it: the
// ground truth of docs/design/evaluation.md §1, the predictions brought onto it (§6.2 step 1).

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"

namespace diastereo::eval {

struct Grid {
  int width = 0, height = 0;
  std::array<double, 6> geotransform{};  // GDAL order, pixel corners
  std::string crs;                       // "EPSG:n" or WKT, as CrsTransform takes it
  std::optional<int> epsg;

  // Map coordinates of the centre of cell (col, row), and back (continuous pixel coordinates,
  // integers at cell centres).
  Point2 cell_centre(double col, double row) const;
  Point2 to_pixel(double x, double y) const;
  bool same_as(const Grid& other) const;  // same size, geotransform (to 1e-9 cell) and CRS
};

// Size, geotransform and CRS of a raster; Error(Input) naming the file when it has neither a
// geotransform nor a CRS (pass `fallback_epsg` to accept a geotransform without CRS).
Grid read_grid(const std::filesystem::path& path, std::optional<int> fallback_epsg = {});

// DFC2019 Track-3 `<AOI>_DSM.txt` (docs/design/evaluation.md §1.2): easting and northing of the
// lower-left corner, size in cells (square), GSD: north-up grid, upper-left corner at
// (xoff, yoff + size·res).
Grid grid_from_dfc_txt(const std::filesystem::path& txt, int epsg);

// The DFC city EPSG from a file name: JAX → 32617, OMA → 32615 (georef_dsm_from_txt.py); none
// for other names.
std::optional<int> dfc_city_epsg(const std::string& file_name);

// The AOI of a DFC file name: its first two '_' tokens ("OMA_247_DSM.tif" → "OMA_247"); empty
// when the name has fewer than three tokens.
std::string dfc_aoi(const std::string& file_name);

}  // namespace diastereo::eval
