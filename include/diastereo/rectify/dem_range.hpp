#pragma once
// The altitude range of an ROI from an exogenous DEM (s2p: SRTM or a user DEM, widened by
// ±100 m; docs/design/rectification.md §2.2).

#include <filesystem>
#include <utility>

#include "diastereo/match/epipolar.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::rectify {

// Min and max of the finite DEM heights over the ground the left-image ROI covers (its corners
// localized at the RPC's altitude extremes, so relief displacement is included), widened by
// `margin_m`. The DEM may be in any CRS GDAL knows; heights must be ellipsoidal like the RPCs.
// Error(Input) when the DEM does not cover the ROI or holds no valid height there.
std::pair<double, double> dem_altitude_range(const std::filesystem::path& dem,
                                             const rpc::RpcModel& left, const Box& roi,
                                             double margin_m = 100.0);

}  // namespace diastereo::rectify
