#pragma once
// A reference DEM in the rectification (docs/design/absolute-heights.md): the altitude range
// of an ROI (s2p: SRTM or a user DEM, widened by ±100 m; docs/design/rectification.md §2.2),
// and the absolute height check of a pair: its survey's triangulated matches against the DEM.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>

#include "diastereo/io/dem.hpp"
#include "diastereo/match/epipolar.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::rectify {

// Min and max of the DEM's ellipsoidal heights over the ground the ROI covers, widened by
// `margin_m`. Error(Input) when the DEM does not cover the ROI or holds no valid height there
// (io::ReferenceDem).
std::pair<double, double> dem_altitude_range(const io::DemSource& dem, const rpc::RpcModel& left,
                                             const Box& roi, double margin_m = 100.0);

// A pair's heights against the DEM: h − DEM at every survey match the DEM covers.
struct DemCheck {
  int count = 0;        // matches with a DEM height under them
  double median_m = 0;  // the pair's offset to the DEM (positive: above it)
  double mad_m = 0;     // 1.4826 · median |d − median|: the spread (DEM error, buildings)
  double coverage = 0;  // share of the matches with a DEM height under them
  std::string dem, vertical;
};
nlohmann::json to_json(const DemCheck& check);
DemCheck dem_check_from_json(const nlohmann::json& doc, const std::filesystem::path& file);

struct SurveyMatch;
// The check over `matches` (full-image pixels with their heights): each localized through the
// left RPC at its height and compared with the DEM there. Fewer than 1 covered match: count 0.
DemCheck check_against_dem(const std::vector<SurveyMatch>& matches, const rpc::RpcModel& left,
                           const io::ReferenceDem& dem);

}  // namespace diastereo::rectify
