#include "diastereo/rectify/options_json.hpp"

#include "diastereo/match/features.hpp"
#include "diastereo/rectify/warp.hpp"

namespace diastereo::rectify {

void read_rectify_keys(io::JsonSection& s, RectifyJob& job, const std::filesystem::path& base) {
  s.get("matcher", job.matcher);
  s.require_known_name("matcher", job.matcher, match::feature_method_from_string);
  s.path("model", job.model, base);
  s.get("warp", job.warp);
  s.require_known_name("warp", job.warp, parse_warp_mode);
  RectifyOptions& o = job.options;
  s.get("margin_px", o.margin_px);
  s.get("quantile", o.quantile);
  s.require(o.quantile >= 0 && o.quantile < 0.5, "quantile", "a share in [0, 0.5)");
  s.get("vertical_gate_px", o.vertical_gate_px);
  s.require(o.vertical_gate_px > 0, "vertical_gate_px", "positive (px)");
  s.get("min_matches", o.min_matches);
  s.require(o.min_matches >= 0, "min_matches", ">= 0");
  s.get("survey_max_pixels", job.survey_max_pixels);
  s.require(job.survey_max_pixels >= 1e4, "survey_max_pixels", "a number >= 10000");
  s.get("row_band_px", job.row_band_px);
  s.require(job.row_band_px >= 0, "row_band_px", "a number >= 0 (0: no band)");
}

void write_rectify_keys(const RectifyJob& job, nlohmann::json& section) {
  section["matcher"] = job.matcher;
  section["model"] = io::optional_path_json(job.model);
  section["warp"] = job.warp;
  section["margin_px"] = job.options.margin_px;
  section["quantile"] = job.options.quantile;
  section["vertical_gate_px"] = job.options.vertical_gate_px;
  section["min_matches"] = job.options.min_matches;
  section["survey_max_pixels"] = job.survey_max_pixels;
  section["row_band_px"] = job.row_band_px;
}

}  // namespace diastereo::rectify
