#pragma once
// A reference DEM as ellipsoidal heights (docs/design/absolute-heights.md §1): any raster GDAL
// reads (Copernicus GLO-30, SRTM, a LiDAR DTM/DSM), in any CRS PROJ knows, with its heights
// brought to the WGS84 ellipsoid (the RPCs' heights) from the DEM's own vertical CRS, or from
// the datum the user names when the file has none.

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/io/crs.hpp"

namespace diastereo::io {

// The datum names `dem_vertical` accepts besides a grid file: "ellipsoid" (no change),
// "egm96" (Debian's proj-data ships its grid, egm96_15.gtx), "egm2008" (its grid,
// egm08_25.gtx or us_nga_egm08_25.tif, is a separate download).
inline constexpr const char* kDemVerticalNames = "ellipsoid, egm96, egm2008 or a PROJ grid file";

struct DemSource {
  std::filesystem::path file;
  // "" (the DEM's own vertical CRS; none: ellipsoidal heights, with a warning naming the key),
  // one of kDemVerticalNames, or the path of a PROJ geoid grid (heights = H + grid value).
  std::string vertical;
  bool empty() const { return file.empty(); }
};

// Whether `vertical` is one of the datum names (not a grid file).
bool is_dem_datum_name(const std::string& vertical);
// Error(Input) naming `key` for a `vertical` that is neither a known name nor an existing file.
void check_dem_vertical(const std::string& vertical, const std::string& key);

// The warning a run with this DEM prints once (its heights assumed ellipsoidal because neither
// its CRS nor `vertical` says otherwise), or empty. Error(Input) as ReferenceDem for a file
// without georeferencing or an unknown vertical CRS.
std::string dem_datum_warning(const DemSource& source);

// A lon/lat box in degrees (WGS84).
struct GeoBox {
  double lon_min = 0, lat_min = 0, lon_max = 0, lat_max = 0;
};

class ReferenceDem {
 public:
  // Reads the cells of `source` that cover `box` (one cell more on every side) and converts
  // them to ellipsoidal heights. Error(Input) naming the file when it has no georeferencing, a
  // rotated grid, a CRS PROJ cannot transform, no cell over the box, no valid height there, an
  // unknown datum, or a geoid grid that is not installed (naming the file to get).
  ReferenceDem(const DemSource& source, const GeoBox& box);

  // The ellipsoidal height at (lon, lat), bilinear between the four nearest cells (the nearest
  // valid ones where some are nodata); nullopt outside the DEM or where it has no data.
  std::optional<double> height(double lon, double lat) const;

  // The DEM cell holding (lon, lat): its index among the cells read and its ellipsoidal height
  // (NaN for nodata); nullopt outside. What an area comparison with the DEM bins by.
  struct Cell {
    std::size_t index = 0;
    double height = 0;
  };
  std::optional<Cell> cell(double lon, double lat) const;

  // Min and max of the valid heights read.
  std::array<double, 2> range() const { return range_; }
  // The share of the box's area the DEM covers with valid heights (0 to 1).
  double coverage() const { return coverage_; }
  // What the heights were converted from, for reports: "ellipsoid", "egm96 (egm96_15.gtx)", ...
  const std::string& vertical() const { return vertical_; }
  // A warning to print once (heights assumed ellipsoidal), or empty.
  const std::string& warning() const { return warning_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::string vertical_, warning_;
  std::array<double, 6> geotransform_{};  // of the window read
  int width_ = 0, height_ = 0;
  std::vector<float> heights_;  // ellipsoidal, NaN nodata
  std::array<double, 2> range_{0, 0};
  double coverage_ = 0;
  std::shared_ptr<const CrsTransform> to_dem_;  // lon/lat → the DEM's horizontal CRS
};

}  // namespace diastereo::io
