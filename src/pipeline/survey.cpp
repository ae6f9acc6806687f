#include "diastereo/pipeline/survey.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/matcher.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The size of the left image, read once per call site (a header read).
std::array<int, 2> left_size(const Plan& plan, int left) {
  const io::RasterInfo info = io::raster_info(plan.config.images[left].image);
  return {info.width, info.height};
}

Box block_box(int bx, int by, const std::array<int, 2>& size) {
  const int x0 = bx * kSurveyBlockPx, y0 = by * kSurveyBlockPx;
  const int x1 = std::min(size[0], x0 + kSurveyBlockPx),
            y1 = std::min(size[1], y0 + kSurveyBlockPx);
  return {double(x0), double(y0), double(x1 - x0), double(y1 - y0)};
}

}  // namespace

rectify::RectifyJob pair_rectify_job(const Config& c, int left, int right) {
  rectify::RectifyJob job = c.rectification;  // the config's options (rectify_options())
  job.left = c.images[left].image;
  job.right = c.images[right].image;
  job.left_rpc = c.images[left].rpc;
  job.right_rpc = c.images[right].rpc;
  job.left_masks = c.images[left].masks;
  job.right_masks = c.images[right].masks;
  job.dem = c.dem;
  if (c.matcher.method == "monster") job.warp = "paper";
  if (c.altitude_range)
    job.options.h_min = (*c.altitude_range)[0], job.options.h_max = (*c.altitude_range)[1];
  return job;
}

SurveyBlock survey_block(const Plan& plan, const Unit& u) {
  const std::array<int, 2> size = left_size(plan, u.left);
  const int bx = (u.tile.x + u.tile.w / 2) / kSurveyBlockPx;
  const int by = (u.tile.y + u.tile.h / 2) / kSurveyBlockPx;
  const bool single = size[0] <= kSurveyBlockPx && size[1] <= kSurveyBlockPx;
  return {u.left, u.right, bx, by, block_box(bx, by, size), single};
}

std::vector<SurveyBlock> survey_blocks(const Plan& plan) {
  std::vector<SurveyBlock> blocks;
  for (const Unit& u : plan.units) {
    const SurveyBlock b = survey_block(plan, u);
    const bool known = std::any_of(blocks.begin(), blocks.end(), [&](const SurveyBlock& k) {
      return k.left == b.left && k.right == b.right && k.bx == b.bx && k.by == b.by;
    });
    if (!known) blocks.push_back(b);
  }
  return blocks;
}

fs::path survey_path(const Plan& plan, const SurveyBlock& block) {
  if (block.single_block)
    return plan.config.output / pair_dir(block.left, block.right) / "survey.json";
  char name[64];
  std::snprintf(name, sizeof name, "survey_y%06d_x%06d.json", int(block.region.y),
                int(block.region.x));
  return plan.config.output / pair_dir(block.left, block.right) / name;
}

std::string survey_fingerprint(const Plan& plan, const SurveyBlock& block) {
  const int left = block.left, right = block.right;
  const json c = to_json(plan.config);
  const Box& box = block.region;
  const json subject = {
      {"left", c["images"][left]},
      {"right", c["images"][right]},
      {"rectification", c["rectification"]},
      {"altitude_range", c["altitude_range"]},
      {"dem", c["dem"]},
      {"dem_vertical", c["dem_vertical"]},
      {"context", survey_context_px(plan.config)},
      {"mask_sha256", {mask_digests(plan.config, left), mask_digests(plan.config, right)}},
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

double survey_context_px(const Config& c) {
  // A quarter tile beyond the block: its border tiles see matches on both sides.
  return std::max(c.tiles.margin, c.tiles.size / 4);
}

rectify::PairSurvey pair_survey(const Plan& plan, const SurveyBlock& block,
                                const io::Provenance& provenance, const Execution& execution,
                                bool recompute) {
  const fs::path path = survey_path(plan, block);
  const std::string fingerprint = survey_fingerprint(plan, block);
  if (!recompute)
    if (auto survey = rectify::read_survey_if_current(path, fingerprint)) return *survey;
  rectify::RectifyJob job = pair_rectify_job(plan.config, block.left, block.right);
  job.options.roi = block.region;
  job.survey_context_px = survey_context_px(plan.config);
  const rectify::PairInputs pair = rectify::read_pair_inputs(job);
  rectify::resolve_dem_range(job, pair);
  match::MatchStats stats;
  rectify::PairSurvey survey = rectify::survey_pair(
      pair, rectify::survey_options(job, pair), rectify::make_canvas_warp(job, pair),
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
  for (const SurveyBlock& block : survey_blocks(plan)) {
    const int left = block.left, right = block.right;
    const rectify::PairSurvey s = pair_survey(plan, block, provenance, execution, recompute);
    if (!s.warning.empty())
      std::cerr << "warning: pair " << left << "-" << right << ": " << s.warning << '\n';
    out.push_back(
        {{"pair", {left, right}},
         {"block", {block.region.x, block.region.y, block.region.width, block.region.height}},
         {"file", fs::relative(survey_path(plan, block), plan.config.output)},
         {"matches_found", s.matches_found},
         {"matches_kept", s.matches.size()},
         {"overview_factor", s.overview_factor},
         {"altitude_range", s.altitude_range},
         {"range_source", s.range_source},
         {"residual_median_px", s.residual_median_px},
         {"warning", s.warning.empty() ? json(nullptr) : json(s.warning)},
         {"dem_check", s.dem_check ? rectify::to_json(*s.dem_check) : json(nullptr)},
         {"seconds", s.seconds}});
  }
  return out;
}

}  // namespace diastereo::pipeline
