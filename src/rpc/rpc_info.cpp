#include "diastereo/rpc/rpc_info.hpp"

#include "diastereo/rpc/read.hpp"
#include "diastereo/rpc/summary.hpp"

namespace diastereo::rpc {

nlohmann::json run_rpc_info(const RpcInfoJob& job) {
  ReadOptions read_options;
  read_options.model_index = job.model_index;
  const RpcModel model = read_rpc(job.input, read_options);
  const bool only_queries = job.footprint_height || job.project || job.localize;
  nlohmann::json out =
      only_queries ? nlohmann::json::object() : summary_json(model, job.input.string());
  if (job.footprint_height) out["footprint"] = footprint_geojson(model, *job.footprint_height);
  if (const auto& p = job.project)
    out["projection"] = projection_json(model, (*p)[0], (*p)[1], (*p)[2]);
  if (const auto& l = job.localize)
    out["localization"] = localization_json(model, (*l)[0], (*l)[1], (*l)[2]);
  return out;
}

}  // namespace diastereo::rpc
