#pragma once
// rpc-info's work: what an RPC camera model says (summary, footprint, projection,
// localization) as one JSON document; the tool prints it as text or JSON.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

namespace diastereo::rpc {

struct RpcInfoJob {
  std::filesystem::path input;  // an image with RPC metadata, or an RPC file
  std::optional<int> model_index;
  std::optional<double> footprint_height;         // m above the ellipsoid
  std::optional<std::array<double, 3>> project;   // lon lat h
  std::optional<std::array<double, 3>> localize;  // x y h
};

// The summary (when no query is asked), then "footprint", "projection" and "localization" as
// asked. Errors: Input (no RPC, an unsupported format).
nlohmann::json run_rpc_info(const RpcInfoJob& job);

}  // namespace diastereo::rpc
