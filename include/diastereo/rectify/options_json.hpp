#pragma once
// The rectification options a configuration may set (docs/config.md, /rectification): matcher,
// model, warp, margin_px, quantile, vertical_gate_px, min_matches, survey_max_pixels and
// row_band_px. This stage owns their names, defaults and checks; they are read into the job
// every pair's rectification starts from.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "diastereo/io/json_section.hpp"
#include "diastereo/rectify/run.hpp"

namespace diastereo::rectify {

// `model` is taken relative to `base`.
void read_rectify_keys(io::JsonSection& section, RectifyJob& job,
                       const std::filesystem::path& base);
void write_rectify_keys(const RectifyJob& job, nlohmann::json& section);

}  // namespace diastereo::rectify
