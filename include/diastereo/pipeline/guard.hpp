#pragma once
// The checks a tile's outputs must pass before the pipeline calls the tile a success
// (docs/design/pair-survey.md §4). A disparity range that misses part of the scene leaves its
// mark: disparities piled on the range bounds, heights outside the pair's range, matches off
// their epipolar lines, or few valid pixels. A tile that fails is recomputed once with the
// pair's whole range (widened); if it fails again the unit fails, loudly, and its points are not
// merged: a DSM that is metres off is never written as a success.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "diastereo/pipeline/plan.hpp"

namespace diastereo::pipeline {

struct TileCheckOptions {
  double max_at_bounds = 0.10;          // share of the tile's points within 1 px of a bound
  double max_outside_range = 0.10;      // share of heights outside the pair's altitude range
  double max_epipolar_rejected = 0.30;  // share of disparities the triangulation rejected
  double max_residual_mad_px = 1.0;     // MAD of the matches' vL − vR after the correction
  double min_valid = 0.05;              // share of the tile's pixels with a point
};

struct TileCheck {
  double at_bounds = 0, outside_range = 0, epipolar_rejected = 0, residual_mad_px = 0, valid = 0;
  std::vector<std::string> failures;  // one sentence per failed check
  bool ok() const { return failures.empty(); }
  std::string summary() const;  // the failures joined, for an error message
  nlohmann::json to_json() const;
};

// Checks the outputs in `unit_dir` (rect/rect.json, disp.tif, height.tif, height.json) of the
// tile against the pair's altitude range.
TileCheck check_tile(const std::filesystem::path& unit_dir, const Tile& tile,
                     const std::array<double, 2>& pair_range, const TileCheckOptions& options = {});

}  // namespace diastereo::pipeline
