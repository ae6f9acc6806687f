#pragma once
// The pair survey of a pipeline run (rectify/survey.hpp): computed once per pair and survey
// block, before its tiles, and kept in <output>/pairs/LL_RR/survey.json (survey_yY_xX.json
// when the left image spans several blocks) with a fingerprint, so that reruns and Slurm units
// reuse it. The blocks are a grid fixed by the left image, not by the ROI: a ROI run's tiles
// are windows of the canvas the whole image's run gives those cells (docs/design/pair-survey.md).

#include <filesystem>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/pipeline/plan.hpp"
#include "diastereo/rectify/rpc_rectify.hpp"

namespace diastereo::pipeline {

// The rectification job of a pair without its tile: images, RPCs, matcher, altitude range and
// the rectification options of the config.
rectify::RectifyJob pair_rectify_job(const Config& config, int left, int right);

// Survey blocks: kSurveyBlockPx squares of the left image from its top-left corner; a tile
// belongs to the block holding its centre. The block is surveyed whole, grown by
// survey_context_px (clipped to the image).
inline constexpr int kSurveyBlockPx = 4096;
struct SurveyBlock {
  int left = 0, right = 0;   // the pair
  int bx = 0, by = 0;        // the block's column and row in the grid
  Box region;                // its pixels in the left image, clipped to it
  bool single_block = true;  // the left image is one block: its survey is survey.json
};
SurveyBlock survey_block(const Plan& plan, const Unit& unit);
std::vector<SurveyBlock> survey_blocks(const Plan& plan);  // every block of a unit, in plan order
double survey_context_px(const Config& config);

std::filesystem::path survey_path(const Plan& plan, const SurveyBlock& block);
std::string survey_fingerprint(const Plan& plan, const SurveyBlock& block);

// The block's survey from its file when it is current, else surveyed now and written
// (atomically: Slurm units of the same pair may race; each writes the same survey).
// `recompute`: survey even when the file is current (diastereo run --force).
rectify::PairSurvey pair_survey(const Plan& plan, const SurveyBlock& block,
                                const io::Provenance& provenance, const Execution& execution,
                                bool recompute = false);

// Why the pair's heights cannot be trusted against the config's DEM (its offset, after the
// anchoring, beyond dem_tolerance_m), or empty: the reason its units fail with.
std::string dem_disagreement(const Config& config, const rectify::PairSurvey& survey, int left,
                             int right);

// run.json's absolute_height from the surveys' summary (survey_plan) and the merge: "dem" with
// every pair's check against it and the offset the merge removed, or "relative"
// (docs/design/absolute-heights.md).
struct MergeReport;
nlohmann::json absolute_height(const Plan& plan, const nlohmann::json& surveys,
                               const MergeReport& merge);
// Opens the config's DEM over the ROI's ground: Error(Input) when it cannot be read, does not
// cover the ROI or has no valid height there; a warning when it covers only part of it.
std::string check_dem_covers(const Config& config);
// The warning of a two-image run without a DEM whose dates are more than a day apart, or "".
std::string unchecked_heights_warning(const Config& config);

// Every pair's surveys (each reused when current unless `recompute`), warnings on stderr; the
// summary run.json keeps. `diastereo run` calls it before its units, `diastereo survey` before
// a Slurm array, so that the units of a pair share one survey instead of each making its own.
nlohmann::json survey_plan(const Plan& plan, bool recompute, const io::Provenance& provenance,
                           const Execution& execution);

}  // namespace diastereo::pipeline
