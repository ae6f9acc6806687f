#include "diastereo/stereo/sgm_match.hpp"

#include <chrono>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/stereo/options.hpp"

namespace diastereo::stereo {
namespace fs = std::filesystem;

fs::path confidence_path_for(const fs::path& disparity) {
  fs::path p = disparity;
  p.replace_extension();
  return p.string() + ".conf.tif";
}

namespace {

ImageF read_single_band(const fs::path& path, int width, int height, const std::string& what) {
  const io::RasterInfo info = io::raster_info(path);
  if (info.band_count() != 1)
    throw_input_error(path.string(), ": the ", what, " must have 1 band, it has ",
                      info.band_count());
  if (info.width != width || info.height != height)
    throw_input_error(path.string(), ": the ", what, " is ", info.width, "x", info.height,
                      " but rect.json says the rectified pair is ", width, "x", height);
  return io::read_raster(path);
}

DisparityWindows make_windows(const SgmMatchJob& job, const rectify::Rectification& r) {
  int d_min = static_cast<int>(std::floor(r.d_min)), d_max = static_cast<int>(std::ceil(r.d_max));
  if (job.range) d_min = (*job.range)[0], d_max = (*job.range)[1];
  if (job.bounds_min.empty() != job.bounds_max.empty())
    throw_usage_error("give both bounds_min and bounds_max, or neither");
  if (job.bounds_min.empty()) return uniform_windows(r.width, r.height, d_min, d_max);
  return windows_from_bounds(read_single_band(job.bounds_min, r.width, r.height, "bounds raster"),
                             read_single_band(job.bounds_max, r.width, r.height, "bounds raster"),
                             d_min, d_max);
}

// The table's options as they ran (stereo/options.hpp), with what they resolve to.
nlohmann::json params_json(const SgmOptions& o, int threads) {
  const AggregationOptions a = aggregation_options(o);
  nlohmann::json params = sgm_options().params(o);
  params["mgm_neighbours"] = o.mgm ? o.mgm_neighbours : 1;
  params["overcount_fix"] = uses_overcount_fix(o);
  params["p1_cost_units"] = a.p1;
  params["p2_cost_units"] = a.p2;
  params["confidence"] = o.confidence;
  params["threads"] = threads;
  return params;
}

nlohmann::json statistics_json(const SgmStats& s) {
  return {{"pixels", s.pixels},
          {"left_valid_pixels", s.left_valid},
          {"valid_pixels", s.valid},
          {"rejected_not_unique", s.not_unique},
          {"lost_in_median", s.median_lost},
          {"rejected_left_right", s.left_right_rejected},
          {"removed_speckles", s.speckles_removed},
          {"rejected_unmatched", s.unmatched_rejected},
          {"removed_foreground_rims", s.rims_removed}};
}

void write_outputs(const SgmMatchJob& job, const fs::path& confidence, const SgmResult& result) {
  io::WriteOptions disparity_options;
  disparity_options.use(job.raster_format);
  disparity_options.band_descriptions = {"disparity (right pixel = (u - d, v))"};
  io::write_raster(job.output, result.disparity, disparity_options);
  if (!job.options.confidence) return;
  io::WriteOptions confidence_options;
  confidence_options.use(job.raster_format);
  confidence_options.nodata = 255;
  confidence_options.band_descriptions = {"passes agreeing with the chosen disparity"};
  io::write_raster(confidence, result.confidence, confidence_options);
}

}  // namespace

nlohmann::json run_sgm_match(const SgmMatchJob& job, const io::Provenance& provenance,
                             const Execution& execution) {
  const auto start = std::chrono::steady_clock::now();
  check_options(job.options);
  if (!job.options.confidence && !job.confidence.empty())
    throw_usage_error("a confidence raster was asked for (", job.confidence.string(),
                      ") with the confidence turned off");
  const fs::path confidence = !job.options.confidence  ? fs::path()
                              : job.confidence.empty() ? confidence_path_for(job.output)
                                                       : job.confidence;
  const rectify::RectifiedPair pair = rectify::read_rectification(job.rectification);
  io::refuse_output_over_inputs(
      {job.output, confidence},
      {job.rectification, pair.left_image, pair.right_image, job.bounds_min, job.bounds_max});
  const rectify::Rectification& r = pair.rectification;
  const DisparityWindows windows = make_windows(job, r);
  const int threads = execution.resolved_threads();
  const MemoryEstimate memory =
      estimate_memory(r.width, r.height, windows.span, job.options, threads);
  check_memory(memory, job.options, r.width, r.height, windows.span);

  const ImageF left = read_single_band(pair.left_image, r.width, r.height, "rectified left image");
  const ImageF right =
      read_single_band(pair.right_image, r.width, r.height, "rectified right image");
  const SgmResult result = match_sgm(left, right, windows, job.options, execution);

  const fs::path sidecar_path = io::sidecar_path_for(job.output);
  if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
  write_outputs(job, confidence, result);

  nlohmann::json inputs = {
      {"rectification", io::path_for_sidecar(sidecar_path, fs::absolute(job.rectification))},
      {"left_image", io::path_for_sidecar(sidecar_path, pair.left_image)},
      {"right_image", io::path_for_sidecar(sidecar_path, pair.right_image)}};
  if (!job.bounds_min.empty()) {
    inputs["bounds_min"] = io::path_for_sidecar(sidecar_path, fs::absolute(job.bounds_min));
    inputs["bounds_max"] = io::path_for_sidecar(sidecar_path, fs::absolute(job.bounds_max));
  }
  nlohmann::json doc =
      io::make_sidecar(kDisparityKind, provenance, inputs, params_json(job.options, threads));
  const SgmStats& s = result.stats;
  doc["method"] = job.options.mgm ? "census-mgm" : "census-sgm";
  doc["device"] = "cpu";
  doc["convention"] = "left (u, v) matches right (u - d, v); NaN = no disparity";
  doc["size"] = {r.width, r.height};
  doc["disparity_range"] = {windows.d_min, windows.d_max};
  doc["per_pixel_bounds"] = !windows.uniform;
  doc["slots_per_pixel"] = windows.span;
  if (job.options.confidence)
    doc["confidence"] = {{"file", io::path_for_sidecar(sidecar_path, fs::absolute(confidence))},
                         {"meaning",
                          "number of aggregation passes whose own minimum is the "
                          "chosen integer disparity"},
                         {"max", job.options.paths},
                         {"nodata", 255}};
  else
    doc["confidence"] = nullptr;  // not computed (SgmOptions::confidence)
  doc["valid_fraction"] = s.pixels ? static_cast<double>(s.valid) / s.pixels : 0.0;
  doc["valid_fraction_of_left_data"] =
      s.left_valid ? static_cast<double>(s.valid) / s.left_valid : 0.0;
  doc["statistics"] = statistics_json(s);
  doc["memory"] = {{"estimate_mib", static_cast<double>(memory.total()) / (1 << 20)},
                   {"limit_mib", job.options.memory_limit_mb}};
  nlohmann::json timings = s.seconds;
  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  doc["timings_s"] = timings;
  io::write_sidecar(sidecar_path, doc);
  return doc;
}

}  // namespace diastereo::stereo
