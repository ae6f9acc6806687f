#pragma once
// dsm-to-disparity as a library call: the GT disparity of a rectified pair (rect.json) from a
// DSM (gt_disparity.hpp), written as gt_disp.tif (float32, NaN invalid) with the vertical
// component Dv beside it and the sidecar kind "gt_disparity" holding the QA statistics. With
// NPY output it also fills the layout the paper's MonSter fine-tuning reads
// (docs/design/monster-contract.md §5.1).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/eval/ground_truth.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"

namespace diastereo::gt {

inline constexpr const char* kGtDisparityKind = "gt_disparity";

struct NpyExport {
  std::filesystem::path root;        // L/, R/, disparity/, homography/ and the pair CSVs
  std::string split = "synchronic";  // which CSV lists the pair: synchronic or diachronic
  int sift_matches = 0;              // the diachronic CSV's num_sift_matches column
};

struct DsmToDisparityJob {
  std::filesystem::path rectification;  // rect.json
  std::filesystem::path dsm;
  eval::GroundTruthOptions dsm_options;  // nodata sentinels, DFC .txt, EPSG (classes unused)
  std::filesystem::path output;          // gt_disp.tif; sidecar gt_disp.json
  std::filesystem::path dv_output;       // empty: X.dv.tif
  int upsample = 4;
  std::filesystem::path matches;    // optional: sparse matches for QA (c)
  std::filesystem::path disparity;  // optional: a dense disparity of the pair for QA (c)
  std::optional<NpyExport> npy;
  io::OutputFormat raster_format;  // --of / --co of every raster written
};

std::filesystem::path dv_path_for(const std::filesystem::path& disparity);

// `<left stem>-<right stem>`, the paper's pair file name.
std::string npy_pair_name(const std::filesystem::path& left, const std::filesystem::path& right);

nlohmann::json run_dsm_to_disparity(const DsmToDisparityJob& job, const io::Provenance& provenance,
                                    const Execution& execution = {});

}  // namespace diastereo::gt
