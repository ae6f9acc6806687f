// The pipeline's bundle-adjustment step: before planning, so that the plan, the surveys and
// every unit read the corrected RPCs (docs/diastereo.md, "Several images";
// docs/design/absolute-heights.md).

#include <iostream>

#include "diastereo/bundle/bundle_adjust.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/diastereo.hpp"
#include "diastereo/pipeline/images.hpp"

namespace diastereo::pipeline {

Config with_bundle_adjustment(const Config& config, bool recompute,
                              const io::Provenance& provenance, const Execution& execution,
                              nlohmann::json* report) {
  if (!config.bundle_adjust_on()) return config;
  bundle::BundleJob job;
  for (const ImageEntry& e : config.images) job.images.push_back({e.image, e.rpc, e.masks});
  const Tile roi = SceneImages(config).roi_in(0);
  job.roi = Window{roi.x, roi.y, roi.w, roi.h};
  job.altitude_range = config.altitude_range;
  if (config.dem_anchoring) job.dem = config.dem;
  job.output_dir = config.output / "bundle";
  std::optional<bundle::BundleResult> result;
  if (!recompute) result = bundle::reusable_result(job);
  try {
    if (!result) result = bundle::run_bundle_adjust(job, provenance, execution);
  } catch (const Error& e) {
    // Asked for by name, a failure is the run's; on by default, the run goes on uncorrected
    // (and a DEM still anchors each pair at the merge), saying so.
    if (config.bundle_adjust || e.kind() != ErrorKind::Input) throw;
    std::cerr << "warning: bundle adjustment skipped: " << e.what() << '\n';
    Config out = config;
    out.bundle_adjust = false;
    if (report) *report = {{"skipped", e.what()}};
    return out;
  }
  Config out = config;
  for (std::size_t k = 0; k < out.images.size(); ++k) out.images[k].rpc = result->rpc_files[k];
  out.bundle_adjust = false;
  out.bundle_adjusted = true;
  if (report) *report = result->report;
  return out;
}

}  // namespace diastereo::pipeline
