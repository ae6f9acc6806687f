#pragma once
// An RpcModel as GDAL's "RPC" metadata domain (what GeoTIFF RPC tags and .RPB files hold), so
// images we write carry their camera as every RPC-aware tool expects it.

#include <map>
#include <string>

#include "diastereo/rpc/model.hpp"

namespace diastereo::rpc {

// Keys LINE_OFF … HEIGHT_SCALE, LINE_NUM_COEFF … SAMP_DEN_COEFF (20 numbers each) with 17
// significant digits, so rpc_from_metadata gives back the same doubles; MIN/MAX_LONG/LAT
// from the scales. Our pixel convention is GDAL's RPC metadata convention (none is shifted).
std::map<std::string, std::string> to_gdal_metadata(const RpcModel& model);

}  // namespace diastereo::rpc
