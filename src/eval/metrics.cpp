#include "diastereo/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "diastereo/core/statistics.hpp"

namespace diastereo::eval {

using diastereo::median;  // numpy's median (core/statistics.hpp)

DsmMetrics dsm_metrics(const ImageF& gt, const ImageF& aligned, double completeness_m) {
  DsmMetrics m;
  m.grid_cells = static_cast<long>(gt.size());
  std::vector<double> errors;
  double sum_abs = 0, sum_sq = 0, sum = 0;
  long complete = 0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const bool g = std::isfinite(gt.data()[i]), p = std::isfinite(aligned.data()[i]);
    m.gt_valid += g, m.pred_valid += p;
    if (!g || !p) continue;
    const double e = double(aligned.data()[i]) - gt.data()[i];
    errors.push_back(e);
    sum_abs += std::abs(e), sum_sq += e * e, sum += e;
    complete += std::abs(e) < completeness_m;
  }
  m.covalid = static_cast<long>(errors.size());
  if (m.gt_valid) m.completeness = double(complete) / m.gt_valid;
  if (errors.empty()) return m;
  const double n = static_cast<double>(errors.size());
  m.mae = sum_abs / n, m.rmse = std::sqrt(sum_sq / n), m.mean_signed = sum / n;
  const double med = median(errors);
  std::vector<double> abs_err(errors.size()), dev(errors.size());
  for (std::size_t i = 0; i < errors.size(); ++i)
    abs_err[i] = std::abs(errors[i]), dev[i] = std::abs(errors[i] - med);
  m.median_abs = median(std::move(abs_err));
  m.nmad = 1.4826 * median(std::move(dev));
  return m;
}

ImageF signed_error(const ImageF& gt, const ImageF& aligned) {
  ImageF e(gt.width(), gt.height(), 1, NAN);
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (std::isfinite(gt.data()[i]) && std::isfinite(aligned.data()[i]))
      e.data()[i] = aligned.data()[i] - gt.data()[i];
  return e;
}

}  // namespace diastereo::eval
