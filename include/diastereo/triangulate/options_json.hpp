#pragma once
// The triangulation options a configuration may set (docs/config.md, /triangulation):
// max_epipolar_error_px, border_trim and filter_3d ([radius in metres, minimum count]). This
// stage owns their names, defaults and checks.

#include <nlohmann/json.hpp>

#include "diastereo/io/json_section.hpp"
#include "diastereo/triangulate/isolated_points.hpp"
#include "diastereo/triangulate/triangulate.hpp"

namespace diastereo::triangulate {

void read_triangulation_keys(io::JsonSection& section, TriangulationOptions& options,
                             IsolatedPointFilter& filter);
void write_triangulation_keys(const TriangulationOptions& options,
                              const IsolatedPointFilter& filter, nlohmann::json& section);

}  // namespace diastereo::triangulate
