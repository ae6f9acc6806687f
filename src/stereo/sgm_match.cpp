#include "diastereo/stereo/sgm_match.hpp"

#include <chrono>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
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
                      " but the pair is ", width, "x", height);
  return io::read_raster(path);
}

DisparityWindows make_windows(const SgmMatchJob& job, const ResolvedPair& pair) {
  const auto [d_min, d_max] = search_range(pair, job.range);
  if (job.bounds_min.empty() != job.bounds_max.empty())
    throw_usage_error("give both bounds_min and bounds_max, or neither");
  if (job.bounds_min.empty()) return uniform_windows(pair.width, pair.height, d_min, d_max);
  return windows_from_bounds(
      read_single_band(job.bounds_min, pair.width, pair.height, "bounds raster"),
      read_single_band(job.bounds_max, pair.width, pair.height, "bounds raster"), d_min, d_max);
}

ImageF read_matched_band(const SgmMatchJob& job, const fs::path& path,
                         const std::vector<mask::MaskFile>& masks) {
  return matching_band(read_pair_image(job.input, path, masks), job.band, path);
}

// The table's options as they ran (stereo/options.hpp), with what they resolve to.
nlohmann::json params_json(const SgmOptions& o, int band, int threads) {
  const AggregationOptions a = aggregation_options(o);
  nlohmann::json params = sgm_options().params(o);
  params["mgm_neighbours"] = o.mgm ? o.mgm_neighbours : 1;
  params["overcount_fix"] = uses_overcount_fix(o);
  params["p1_cost_units"] = a.p1;
  params["p2_cost_units"] = a.p2;
  params["confidence"] = o.confidence;
  params["band"] = band > 0 ? nlohmann::json(band) : nlohmann::json("mean");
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
  if (job.band < 0)
    throw_usage_error("band must be 0 (the mean of the bands) or more, got ", job.band);
  const ResolvedPair pair = resolve_pair(job.input);
  std::vector<fs::path> inputs_read = pair_files(job.input, pair);
  inputs_read.insert(inputs_read.end(), {job.bounds_min, job.bounds_max});
  io::refuse_output_over_inputs({job.output, confidence}, inputs_read);
  const DisparityWindows windows = make_windows(job, pair);
  const int threads = execution.resolved_threads();
  const MemoryEstimate memory =
      estimate_memory(pair.width, pair.height, windows.span, job.options, threads);
  check_memory(memory, job.options, pair.width, pair.height, windows.span);

  const ImageF left = read_matched_band(job, pair.left_image, job.input.left_masks);
  const ImageF right = read_matched_band(job, pair.right_image, job.input.right_masks);
  const SgmResult result = match_sgm(left, right, windows, job.options, execution);

  const fs::path sidecar_path = io::sidecar_path_for(job.output);
  if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
  write_outputs(job, confidence, result);

  nlohmann::json inputs = pair_inputs_json(job.input, pair, sidecar_path);
  if (!job.bounds_min.empty()) {
    inputs["bounds_min"] = io::path_for_sidecar(sidecar_path, fs::absolute(job.bounds_min));
    inputs["bounds_max"] = io::path_for_sidecar(sidecar_path, fs::absolute(job.bounds_max));
  }
  nlohmann::json doc = io::make_sidecar(kDisparityKind, provenance, inputs,
                                        params_json(job.options, job.band, threads));
  doc["params"]["left_masks"] = mask::to_json(job.input.left_masks);
  doc["params"]["right_masks"] = mask::to_json(job.input.right_masks);
  const SgmStats& s = result.stats;
  doc["method"] = job.options.mgm ? "census-mgm" : "census-sgm";
  doc["device"] = "cpu";
  doc["convention"] = "left (u, v) matches right (u - d, v); NaN = no disparity";
  doc["size"] = {pair.width, pair.height};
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
