#pragma once
// sgm-match as a library call (the executable and the pipeline driver both use it): reads
// rect.json and its rectified pair, or two images rectified elsewhere (stereo/pair_input.hpp),
// checks the memory budget before reading any image, matches,
// and writes the disparity, the confidence raster and the "disparity" sidecar, data first and
// sidecar last (docs/architecture.md §4, §7).

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/stereo/pair_input.hpp"
#include "diastereo/stereo/sgm.hpp"

namespace diastereo::stereo {

inline constexpr const char* kDisparityKind = "disparity";

struct SgmMatchJob {
  PairSource input;                              // rect.json, or LEFT RIGHT
  std::filesystem::path output;                  // disp.tif; its sidecar is disp.json
  std::filesystem::path confidence;              // empty: confidence_path_for(output)
  std::filesystem::path bounds_min, bounds_max;  // optional per-pixel bounds (both or neither)
  std::optional<std::array<int, 2>> range;       // replaces rect.json's [d_min, d_max]
  int band = 0;  // the band matched (1-based); 0: the mean of the bands
  SgmOptions options;
  io::OutputFormat raster_format;  // --of / --co of every raster written
};

// X.tif → X.conf.tif beside it.
std::filesystem::path confidence_path_for(const std::filesystem::path& disparity);

// Runs the job and returns the sidecar it wrote. Errors: Usage (options, no range for two
// images), Input (rect.json, images of different sizes, a band out of range, bounds), Resource
// (memory budget).
nlohmann::json run_sgm_match(const SgmMatchJob& job, const io::Provenance& provenance,
                             const Execution& execution = {});

}  // namespace diastereo::stereo
