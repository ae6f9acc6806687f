// QA figures of a GT disparity (docs/design/rectification.md §8.2).

#include <algorithm>
#include <cmath>
#include <vector>

#include "diastereo/gt/gt_disparity.hpp"

namespace diastereo::gt {
using nlohmann::json;

namespace {

double quantile(std::vector<double>& v, double q) {
  const std::size_t k = static_cast<std::size_t>(std::lround(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// count, median, MAD (median |x − median|), min, max, p01, p99 of the values; null fields empty.
json summary(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}, {"median", nullptr}, {"mad", nullptr}};
  const double med = quantile(v, 0.5);
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  json out = {{"count", v.size()}, {"median", med}, {"min", *lo}, {"max", *hi}};
  out["p01"] = quantile(v, 0.01);
  out["p99"] = quantile(v, 0.99);
  std::vector<double> dev(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - med);
  out["mad"] = quantile(dev, 0.5);
  return out;
}

double sample_nan(const ImageF& map, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= map.width() || y0 + 1 >= map.height()) return NAN;
  const double fx = u - x0, fy = v - y0;
  return (1 - fy) * ((1 - fx) * map(x0, y0) + fx * map(x0 + 1, y0)) +
         fy * ((1 - fx) * map(x0, y0 + 1) + fx * map(x0 + 1, y0 + 1));
}

}  // namespace

json gt_disparity_qa(const GtDisparity& gt, const rectify::Rectification& r) {
  std::vector<double> d, dv;
  long below = 0, above = 0, non_positive = 0;
  for (std::size_t i = 0; i < gt.d.size(); ++i) {
    const float x = gt.d.data()[i];
    if (!std::isfinite(x)) continue;
    d.push_back(x), dv.push_back(gt.dv.data()[i]);
    below += x<r.d_min, above += x> r.d_max, non_positive += x <= 0;
  }
  const double n = static_cast<double>(d.size());
  json out = {{"pixels", gt.d.size()},
              {"valid_pixels", d.size()},
              {"valid_fraction", gt.d.size() ? n / gt.d.size() : 0.0},
              {"disparity", summary(d)},
              {"rect_disparity_range", {r.d_min, r.d_max}},
              {"below_range_fraction", n ? below / n : 0.0},
              {"above_range_fraction", n ? above / n : 0.0},
              {"non_positive_fraction", n ? non_positive / n : 0.0},
              {"right_outside_fraction", n ? gt.right_outside / n : 0.0},
              {"localization_failures", gt.not_converged}};
  json v = summary(dv);
  double max_abs = 0;
  for (double x : dv) max_abs = std::max(max_abs, std::abs(x));
  v["max_abs"] = max_abs;
  out["dv"] = v;
  return out;
}

json match_offset_qa(const match::Matches& matches, const GtDisparity& gt,
                     const rectify::Rectification& r) {
  std::vector<double> diff;
  for (const match::Match& m : matches) {
    const Point2 a = r.h_left.apply(m.left), b = r.h_right.apply(m.right);
    const double d = sample_nan(gt.d, a.x, a.y);
    if (std::isfinite(d)) diff.push_back((a.x - b.x) - d);
  }
  json out = summary(diff);
  out["matches"] = matches.size();
  out["meaning"] = "(u_L - u_R) of the match minus the GT D at the match";
  return out;
}

json disparity_offset_qa(const ImageF& disparity, const GtDisparity& gt) {
  std::vector<double> diff;
  long within = 0;
  for (std::size_t i = 0; i < gt.d.size(); ++i) {
    const float a = disparity.data()[i], b = gt.d.data()[i];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    diff.push_back(double(a) - b);
    within += std::abs(double(a) - b) <= 1;
  }
  json out = summary(diff);
  out["within_1px_fraction"] = diff.empty() ? 0.0 : double(within) / diff.size();
  out["meaning"] = "matched disparity minus GT D, over pixels where both are defined";
  return out;
}

}  // namespace diastereo::gt
