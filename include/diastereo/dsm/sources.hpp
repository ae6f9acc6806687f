#pragma once
// The point clouds a DSM is made from: PLY or LAS files, or the "pointcloud" sidecars of
// triangulate, each with its CRS, streamed chunk by chunk into the DSM's CRS.

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/ply.hpp"

namespace diastereo::dsm {

inline constexpr const char* kPointCloudKind = "pointcloud";

struct CloudSource {
  std::filesystem::path given;   // as on the command line (PLY, LAS or sidecar)
  std::filesystem::path ply;     // the cloud file itself (PLY or LAS; the sidecars' "ply" key)
  bool las = false;              // a LAS file (its "LASF" signature), else PLY
  int epsg = 0;                  // its CRS
  std::size_t count = 0;         // points in the file
  bool crs_from_option = false;  // the file named no CRS; --crs gave it
};

// Opens the header of `input` (a .json "pointcloud" sidecar whose field "cloud" names the
// cloud, or a PLY or LAS file, told apart by their first bytes). A cloud without a CRS (PLY
// comment, LAS WKT or GeoTIFF keys) takes `fallback_epsg`; without either: Error(Input) naming
// the file and --crs. Unknown EPSG codes are Error(Input).
CloudSource open_source(const std::filesystem::path& input, int fallback_epsg);

// Checks that PROJ knows EPSG:<code> (Error(Input) naming `what` otherwise).
void check_epsg_known(int epsg, const std::string& what);

// Streams the points of `source` in chunks of at most `chunk_points`, their (x, y) transformed
// into `target_crs` (anything PROJ takes) when the source's CRS differs from `target_epsg`.
// Points that cannot be transformed become NaN. `visit(chunk)` gets each chunk's xyz.
void stream_points(const CloudSource& source, int target_epsg, const std::string& target_crs,
                   std::size_t chunk_points,
                   const std::function<void(const std::vector<double>& xyz)>& visit);

}  // namespace diastereo::dsm

namespace diastereo::dsm {
// "32631", "EPSG:32631" or "epsg:32631" → 32631; Error(Usage) naming `option` otherwise.
int parse_epsg(const std::string& text, const std::string& option);
}  // namespace diastereo::dsm
