#pragma once
// RPC models as JSON. Keys follow rpcm (row_offset ... alt_scale, row_num, row_den, col_num,
// col_den; lon_num, lon_den, lat_num, lat_den for the optional inverse coefficients). Three
// shapes are read:
//   - our sidecar {"schema": "diastereo.rpc", "schema_version": 1, "rpc": {...}, "sensor",
//     "source_format", "image_size": [w, h]}; other schema names or versions are refused;
//   - the DFC2019 form {"rpc": {...}, "width": w, "height": h, ...};
//   - a bare rpcm object {"row_offset": ..., ...}.
// to_json writes the sidecar shape with every double in its shortest exact form, so
// rpc_from_json(to_json(m)) == m, bit for bit, format and sensor included.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "diastereo/rpc/model.hpp"

namespace diastereo::rpc {

inline constexpr const char* kRpcJsonSchema = "diastereo.rpc";
inline constexpr int kRpcJsonSchemaVersion = 1;

// Throws Error(Input) naming `source` and the JSON field at fault.
RpcModel rpc_from_json(const nlohmann::json& document, const std::string& source);
nlohmann::json to_json(const RpcModel& model);

// Parses the file as JSON, then rpc_from_json.
RpcModel read_rpc_json(const std::filesystem::path& path);

}  // namespace diastereo::rpc
