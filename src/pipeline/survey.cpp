#include "diastereo/pipeline/survey.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "diastereo/core/error.hpp"
#include "diastereo/match/matcher.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The bounding box of the pair's tiles in its left image.
Box tiles_box(const Plan& plan, int left, int right) {
  int x0 = 1 << 30, y0 = x0, x1 = -x0, y1 = -x0;
  for (const Unit& u : plan.units) {
    if (u.left != left || u.right != right) continue;
    x0 = std::min(x0, u.tile.x), y0 = std::min(y0, u.tile.y);
    x1 = std::max(x1, u.tile.x + u.tile.w), y1 = std::max(y1, u.tile.y + u.tile.h);
  }
  return {double(x0), double(y0), double(x1 - x0), double(y1 - y0)};
}

}  // namespace

rectify::RectifyJob pair_rectify_job(const Config& c, int left, int right) {
  rectify::RectifyJob job = c.rectification;  // the config's options (rectify::read_rectify_keys)
  job.left = c.images[left].image;
  job.right = c.images[right].image;
  job.left_rpc = c.images[left].rpc;
  job.right_rpc = c.images[right].rpc;
  job.dem = c.dem;
  if (c.matcher.method == "monster") job.warp = "paper";
  if (c.altitude_range)
    job.options.h_min = (*c.altitude_range)[0], job.options.h_max = (*c.altitude_range)[1];
  return job;
}

fs::path survey_path(const Plan& plan, int left, int right) {
  return plan.config.output / pair_dir(left, right) / "survey.json";
}

std::string survey_fingerprint(const Plan& plan, int left, int right) {
  const json c = to_json(plan.config);
  const Box box = tiles_box(plan, left, right);
  const json subject = {{"left", c["images"][left]},
                        {"right", c["images"][right]},
                        {"rectification", c["rectification"]},
                        {"altitude_range", c["altitude_range"]},
                        {"dem", c["dem"]},
                        {"dem_vertical", c["dem_vertical"]},
                        {"tile_size", plan.config.tiles.size},
                        {"region", {box.x, box.y, box.width, box.height}}};
  return stable_hash(subject.dump());
}

std::string dem_disagreement(const Config& c, const rectify::PairSurvey& survey, int left,
                             int right) {
  if (!survey.dem_check || survey.dem_check->count == 0) return "";
  const rectify::DemCheck& d = *survey.dem_check;
  // A pair the merge anchors by its own offset is off by nothing once there.
  const bool offset_at_merge = c.dem_anchoring && !c.bundle_adjusted;
  const double residual = offset_at_merge ? 0.0 : d.median_m;
  if (std::abs(residual) <= c.dem_tolerance()) return "";
  return cat("pair ", left, "-", right, ": its heights lie ", d.median_m,
             " m from the DEM (median over ", d.count, " survey matches, MAD ", d.mad_m,
             " m), beyond dem_tolerance_m = ", c.dem_tolerance(), " m",
             c.dem_anchoring ? " after the anchoring" : " (dem_anchoring is off)",
             ": its RPCs' pointing is off, or the DEM's datum is not dem_vertical's");
}

rectify::PairSurvey pair_survey(const Plan& plan, int left, int right,
                                const io::Provenance& provenance, const Execution& execution,
                                bool recompute) {
  const fs::path path = survey_path(plan, left, right);
  const std::string fingerprint = survey_fingerprint(plan, left, right);
  if (!recompute)
    if (auto survey = rectify::read_survey_if_current(path, fingerprint)) return *survey;
  rectify::RectifyJob job = pair_rectify_job(plan.config, left, right);
  job.options.roi = tiles_box(plan, left, right);
  // A quarter tile beyond the ROI: its border tiles see matches on both sides.
  job.survey_context_px = std::max(plan.config.tiles.margin, plan.config.tiles.size / 4);
  const rectify::PairInputs pair = rectify::read_pair_inputs(job);
  rectify::resolve_dem_range(job, pair);
  match::MatchStats stats;
  rectify::PairSurvey survey =
      rectify::survey_pair(pair, rectify::survey_options(job, pair), rectify::make_canvas_warp(job),
                           rectify::make_rectified_matcher(job, stats), execution);
  survey.matcher = job.matcher;
  survey.match_stats = match::to_json(stats);
  rectify::check_survey_against_dem(job, pair, survey);
  fs::create_directories(path.parent_path());
  rectify::write_survey(path, survey, fingerprint, provenance);
  return survey;
}

json survey_plan(const Plan& plan, bool recompute, const io::Provenance& provenance,
                 const Execution& execution) {
  json out = json::array();
  for (const auto& [left, right] : plan.pairs) {
    const rectify::PairSurvey s = pair_survey(plan, left, right, provenance, execution, recompute);
    if (!s.warning.empty())
      std::cerr << "warning: pair " << left << "-" << right << ": " << s.warning << '\n';
    out.push_back({{"pair", {left, right}},
                   {"file", fs::relative(survey_path(plan, left, right), plan.config.output)},
                   {"matches_found", s.matches_found},
                   {"matches_kept", s.matches.size()},
                   {"overview_factor", s.overview_factor},
                   {"altitude_range", s.altitude_range},
                   {"range_source", s.range_source},
                   {"warning", s.warning.empty() ? json(nullptr) : json(s.warning)},
                   {"dem_check", s.dem_check ? rectify::to_json(*s.dem_check) : json(nullptr)},
                   {"seconds", s.seconds}});
  }
  return out;
}

}  // namespace diastereo::pipeline
