#pragma once
// eval-disparity as a library: the paper's aerial benchmark protocol (docs/design/evaluation.md
// §8). GT: KITTI-style 16-bit PNG (value / 256, 0 = invalid) or a float raster (NaN = invalid).
// Per pair over the valid GT pixels, e = pred − gt: EPE = mean |e|, RMSE, good@τ = share with
// |e| ≤ τ for τ = 1, 3, 5 px. A prediction that is NaN on a valid GT pixel counts as not good
// and is left out of EPE and RMSE (the reference's network is dense, so it never has any);
// `coverage` says how many were compared. Pooled: pixel-weighted means of the per-pair values,
// and, as the reference's "RMSE" does, the pixel-weighted mean of the per-pair RMSEs (a quirk:
// not a pooled RMSE, which is reported beside it).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/io/sidecar.hpp"

namespace diastereo::eval {

inline constexpr const char* kDisparityEvaluationKind = "disparity_evaluation";

// How a GT disparity file is read, for datasets that are not in our convention
// (docs/eval-disparity.md, "GT of other datasets").
struct GtReading {
  // A no-data value the file does not declare (US3D / DFC2019 Track 2 use -999); a declared
  // nodata, NaN, and 0 in a KITTI PNG always count as invalid.
  std::optional<double> nodata;
  // The GT's sign against ours (left (u, v) matches right (u - d, v)): a GT where the right
  // pixel is (u + d, v) is negated on reading.
  bool negate = false;
};

// .png: uint16 / 256 with 0 → NaN; .npy / .iio: a one-channel NPY array (the training layout's
// disparity/, read_npy_image); anything else: band 1 as float; non-finite → NaN. Then
// `reading`: its nodata → NaN, and the sign.
ImageF read_disparity_gt(const std::filesystem::path& path, const GtReading& reading = {});

struct DisparityMetrics {
  long valid_gt = 0, compared = 0;
  double epe = NAN, rmse = NAN, good1 = NAN, good3 = NAN, good5 = NAN;
  double coverage() const { return valid_gt ? double(compared) / valid_gt : NAN; }
};

// Same sizes, or `pred` smaller: then compared with the centre crop of `gt` at
// ((H − h) / 2, (W − w) / 2) (integer division), as the reference crops to 1024 px.
DisparityMetrics disparity_metrics(const ImageF& pred, const ImageF& gt);

struct PooledDisparityMetrics {
  long pairs = 0, valid_gt = 0, compared = 0;
  double epe = NAN, good1 = NAN, good3 = NAN, good5 = NAN;
  double rmse_reference = NAN;  // Σ valid·rmse / Σ valid (the reference's global "RMSE")
  double rmse_pooled = NAN;     // sqrt of the pooled mean squared error
};
PooledDisparityMetrics pool(const std::vector<DisparityMetrics>& pairs);

struct DisparityPair {
  std::filesystem::path prediction, ground_truth;
  std::string name;  // default: the prediction's file name
};

struct EvalDisparityJob {
  std::vector<DisparityPair> pairs;
  std::filesystem::path output;     // metrics JSON (sidecar kind "disparity_evaluation")
  std::filesystem::path pairs_csv;  // optional: file,epe,rmse,good1,good3,good5,...
  GtReading gt;                     // how every GT file is read
};

// Pairs from a CSV with a header naming `pred` (or `prediction`) and `gt` columns, optional
// `name`; relative paths are relative to the CSV's folder.
std::vector<DisparityPair> read_disparity_pair_list(const std::filesystem::path& csv);

nlohmann::json run_eval_disparity(const EvalDisparityJob& job, const io::Provenance& provenance,
                                  const Execution& execution = {});

}  // namespace diastereo::eval
