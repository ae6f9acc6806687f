#include <map>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/pipeline/run.hpp"
#include "diastereo/pipeline/survey.hpp"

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

// The vertical offset of each pair to the DEM, removed at the merge when the DEM anchors the
// heights and no bundle adjustment did (docs/design/absolute-heights.md §3): the median of
// its survey's heights against the DEM. 0 for a pair the DEM does not reach.
double pair_dem_offset(const Plan& plan, int left, int right) {
  const auto survey = rectify::read_survey_if_current(survey_path(plan, left, right),
                                                      survey_fingerprint(plan, left, right));
  if (!survey || !survey->dem_check || survey->dem_check->count == 0) return 0;
  return survey->dem_check->median_m;
}

dsm::RasterizeJob rasterize_job(const Plan& plan,
                                const std::map<std::array<int, 2>, std::vector<fs::path>>& clouds) {
  dsm::RasterizeJob job = plan.config.dsm.raster;  // dsm::read_rasterize_keys
  const Config& c = plan.config;
  const bool offsets = !c.dem.empty() && c.dem_anchoring && !c.bundle_adjusted;
  for (const auto& [pair, files] : clouds) {
    job.groups.push_back(files);
    if (offsets) job.group_offsets_m.push_back(pair_dem_offset(plan, pair[0], pair[1]));
  }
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
  report.dsm = dsm::run_rasterize(rasterize_job(plan, clouds), provenance, execution);
  return report;
}

}  // namespace diastereo::pipeline
