#pragma once
// The pair survey of a pipeline run (rectify/survey.hpp): computed once per pair, before its
// tiles, over the region its tiles cover grown by one tile size, and kept in
// <output>/pairs/LL_RR/survey.json with a fingerprint, so that reruns and Slurm units reuse it.

#include <filesystem>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/pipeline/plan.hpp"
#include "diastereo/rectify/run.hpp"

namespace diastereo::pipeline {

// The rectification job of a pair without its tile: images, RPCs, matcher, altitude range and
// the rectification options of the config.
rectify::RectifyJob pair_rectify_job(const Config& config, int left, int right);

std::filesystem::path survey_path(const Plan& plan, int left, int right);
std::string survey_fingerprint(const Plan& plan, int left, int right);

// The pair's survey from survey.json when it is current, else surveyed now and written
// (atomically: Slurm units of the same pair may race; each writes the same survey).
// `recompute`: survey even when survey.json is current (diastereo run --force).
rectify::PairSurvey pair_survey(const Plan& plan, int left, int right,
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

// Every pair's survey (each reused when current unless `recompute`), warnings on stderr; the
// summary run.json keeps. `diastereo run` calls it before its units, `diastereo survey` before
// a Slurm array, so that the units of a pair share one survey instead of each making its own.
nlohmann::json survey_plan(const Plan& plan, bool recompute, const io::Provenance& provenance,
                           const Execution& execution);

}  // namespace diastereo::pipeline
