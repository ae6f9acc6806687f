#pragma once
// The parts of the run report, each from a RunFolder (report_folder.hpp): the tile maps
// (report_tiles.cpp), the whole page (report_html.cpp) and the DSM's STAC item
// (report_stac.cpp). Internal to src/pipeline/report_*.cpp.

#include <nlohmann/json.hpp>
#include <string>

#include "report_folder.hpp"

namespace diastereo::pipeline::report_detail {

// The legend, then per pair an inline SVG of its left image with each unit's tile coloured by
// status (a <title> tooltip each) and the same facts as a table.
std::string tile_maps(const RunFolder& folder);
// The CSS of the status chips (legend, table), matching the SVG patterns.
std::string status_css();

// report.html: one self-contained page, no script, nothing fetched.
std::string report_page(const RunFolder& folder);

// The STAC 1.0.0 Item of the DSM; null when the run wrote no DSM.
nlohmann::json stac_item(const RunFolder& folder);

}  // namespace diastereo::pipeline::report_detail
