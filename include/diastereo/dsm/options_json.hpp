#pragma once
// The rasterization options a configuration may set (docs/config.md, /dsm): resolution, epsg,
// aggregation, fusion, fusion_threshold, register_heights, bounds ([xmin, ymin, xmax, ymax] in the DSM CRS), like and fill_holes.
// This stage owns their names, defaults and checks; they are read into the job a merge starts
// from.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/json_section.hpp"

namespace diastereo::dsm {

// `like` is taken relative to `base`.
void read_rasterize_keys(io::JsonSection& section, RasterizeJob& job,
                         const std::filesystem::path& base);
void write_rasterize_keys(const RasterizeJob& job, nlohmann::json& section);

}  // namespace diastereo::dsm
