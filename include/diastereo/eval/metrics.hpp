#pragma once
// Per-pair DSM metrics (docs/design/evaluation.md §6.3) over the cells where both the (masked) GT
// and the aligned prediction are finite, e = aligned − gt: MAE (the paper's only metric), and as
// extras RMSE, median |e|, NMAD = 1.4826·median(|e − median(e)|), and the DFC2019 completeness
// (share of valid GT cells whose aligned prediction is within 1 m).

#include <optional>

#include "diastereo/core/image.hpp"

namespace diastereo::eval {

struct DsmMetrics {
  long grid_cells = 0, gt_valid = 0, pred_valid = 0, covalid = 0;
  // Undefined (empty) without co-valid cells: never reported as 0.
  std::optional<double> mae, rmse, median_abs, nmad, mean_signed, completeness;
};

DsmMetrics dsm_metrics(const ImageF& gt, const ImageF& aligned, double completeness_m = 1.0);

// The signed error aligned − gt, NaN where either is NaN.
ImageF signed_error(const ImageF& gt, const ImageF& aligned);

}  // namespace diastereo::eval
