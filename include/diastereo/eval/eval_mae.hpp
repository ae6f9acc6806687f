#pragma once
// eval-mae as a library call: a predicted DSM against the GT DSM the paper's way
// (docs/design/evaluation.md §6): prediction brought onto the GT grid, three variants of the GT
// (raw; without trees and water, CLS 5 and 9: the paper's "filtered"; without water), each
// registered on its own (integer NCC shift + mean vertical offset) and scored. Writes
// report.json, sidecar kind "evaluation", and optionally the signed error map and its picture.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/eval/ground_truth.hpp"
#include "diastereo/eval/registration.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"

namespace diastereo::eval {

inline constexpr const char* kEvaluationKind = "evaluation";

// What eval-table groups by; empty fields get defaults from the file names (default_labels).
struct EvalLabels {
  std::string method, dataset, aoi, split, pair;
};

struct GtVariant {
  const char* name;          // "raw", "no_trees_water", "no_water"
  const char* paper_column;  // the reference's summary.csv column: mae, mae_filtered, mae_no_water
  bool remove_trees, remove_water;
};
const std::vector<GtVariant>& gt_variants();

struct EvalMaeJob {
  std::filesystem::path prediction, ground_truth, output;  // output: report.json
  GroundTruthOptions gt;
  bool align = true;
  RegistrationOptions registration;
  double completeness_m = 1.0;
  EvalLabels labels;
  std::filesystem::path error_map, quicklook;  // optional outputs
  std::string map_variant = "no_trees_water";  // the variant the error map shows
  double quicklook_range_m = 0;                // 0: from the errors (error_picture_range)
  io::OutputFormat raster_format;              // --of / --co of every raster written
};

// Labels with every empty field filled: aoi = the DFC AOI of the GT name (OMA_247), else the
// GT's folder name; dataset = DFC2019 for JAX/OMA names, "synthetic" beside a synth-scene
// scene.json, else "unknown"; split = a path component of the prediction named synchronic or
// diachronic, else "unknown"; method = the prediction sidecar's "method", else "unknown";
// pair = the prediction's file stem, or its folder's name for generic stems (dsm, pred_dsm).
EvalLabels default_labels(const EvalMaeJob& job);

// Runs the job and returns the report it wrote. The report's "status" is the raw variant's:
// "ok", "no_overlap", "no_valid_pixels" (no co-valid cell: MAE undefined, written as null) or
// "no_gt_pixels". Errors: Usage (options), Input (unreadable or inconsistent files).
nlohmann::json run_eval_mae(const EvalMaeJob& job, const io::Provenance& provenance,
                            const Execution& execution = {});

}  // namespace diastereo::eval
