#include <map>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/pipeline/diastereo.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::string list_units(const Plan& plan, const std::vector<int>& indices) {
  std::string text;
  for (std::size_t k = 0; k < indices.size() && k < 20; ++k)
    text += (k ? ", " : "") + std::to_string(indices[k]) + " (" + plan.units[indices[k]].dir + ")";
  if (indices.size() > 20) text += ", ... (" + std::to_string(indices.size()) + " in all)";
  return text;
}

namespace {

dsm::RasterizeJob rasterize_job(const Plan& plan,
                                const std::map<std::array<int, 2>, std::vector<fs::path>>& clouds) {
  dsm::RasterizeJob job = plan.config.dsm.raster;  // dsm::rasterize_options()
  // With a DEM to anchor to, every pair's DSM is moved onto it before fusion: what a
  // bundle adjustment's height gauge (from sparse tie points) leaves, or the whole pointing
  // error of a pair without it (docs/design/absolute-heights.md §3).
  if (plan.config.dem_anchoring) job.anchor_dem = plan.config.dem;
  for (const auto& [pair, files] : clouds) job.groups.push_back(files);
  job.output = plan.config.output / "dsm.tif";
  if (plan.config.dsm.quicklook) job.quicklook = plan.config.output / "dsm.png";
  job.count = plan.config.output / "dsm_count.tif";
  if (clouds.size() > 1 && job.fusion.method != dsm::Fusion::None) {
    job.pair_count = plan.config.output / "dsm_pairs.tif";
    job.spread = plan.config.output / "dsm_spread.tif";
  }
  if (!job.like.empty()) job.t_srs_epsg = 0;  // the like raster's CRS
  if (job.groups.size() == 1) job.fusion.method = dsm::Fusion::None;
  return job;
}

}  // namespace

MergeReport merge_plan(const Plan& plan, bool partial, const io::Provenance& provenance,
                       const Execution& execution) {
  MergeReport report;
  std::map<std::array<int, 2>, std::vector<fs::path>> clouds;  // by pair, in plan order
  for (const Unit& u : plan.units) {
    if (unit_complete(plan, u))
      clouds[{u.left, u.right}].push_back(unit_folder(plan, u) / "cloud.json");
    else
      report.missing.push_back(u.index);
  }
  if (!report.missing.empty() && !partial) return report;  // the caller lists them
  if (clouds.empty())
    throw_input_error("merge: no unit of the plan is complete; nothing to rasterize");
  for (const auto& [pair, files] : clouds) report.pairs.push_back(pair);
  report.dsm = dsm::run_rasterize_dsm(rasterize_job(plan, clouds), provenance, execution);
  return report;
}

}  // namespace diastereo::pipeline
