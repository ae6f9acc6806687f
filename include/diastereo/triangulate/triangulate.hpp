#pragma once
// triangulate as a library call (the executable and the pipeline driver both use it): reads a
// disparity and its rect.json, triangulates, optionally filters isolated points, and writes the
// heights (rectified-left grid), the epipolar-error raster, the coloured point cloud (PLY or
// LAS 1.4) and the heights on the left image grid, each with its sidecar, data first and
// sidecars last.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/las.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/triangulate/heights.hpp"
#include "diastereo/triangulate/isolated_points.hpp"

namespace diastereo::triangulate {

inline constexpr const char* kHeightsKind = "heights";
inline constexpr const char* kPointCloudKind = "pointcloud";

struct TriangulateJob {
  std::filesystem::path disparity;       // disp.tif or its sidecar disp.json
  std::filesystem::path rectification;   // empty: the one the disparity's sidecar names
  std::filesystem::path output;          // height.tif; sidecar height.json
  std::filesystem::path epipolar_error;  // empty: X.epipolar.tif beside the output
  std::filesystem::path cloud;           // empty: cloud.ply (cloud.las) beside the output
  bool write_cloud = true;
  io::CloudFormat cloud_format = io::CloudFormat::Ply;
  int pair_index = 0;   // the LAS cloud's "pair_index" of every point (the pipeline's pair)
  bool colours = true;  // from the rectified left image
  std::filesystem::path left_grid;  // optional: heights on the left image grid
  std::string t_srs;                // "EPSG:<code>"; empty: UTM of the ROI centre
  TriangulationOptions options;
  IsolatedPointFilter filter;
  io::OutputFormat raster_format;  // --of / --co of every raster written
  // No point surviving is then no error: the outputs are written empty, for a caller that
  // judges the result itself (the pipeline's tile checks, which retry such a tile).
  bool allow_empty = false;
};

// X.tif → X.epipolar.tif; X.tif → cloud.ply (cloud.las) in X's folder.
std::filesystem::path epipolar_error_path_for(const std::filesystem::path& heights);
std::filesystem::path cloud_path_for(const std::filesystem::path& heights,
                                     io::CloudFormat format = io::CloudFormat::Ply);

// Parses "EPSG:<code>" (or a bare code); Error(Usage) otherwise.
int parse_epsg(const std::string& crs);

// Runs the job and returns the heights sidecar it wrote. Errors: Usage (options), Input
// (disparity or rect.json missing, inconsistent, or without a single valid disparity; no point
// survives), Runtime (writing).
nlohmann::json run_triangulate(const TriangulateJob& job, const io::Provenance& provenance,
                               const Execution& execution = {});

}  // namespace diastereo::triangulate
