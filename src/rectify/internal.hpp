#pragma once
// Pieces the rectification's files share (internal to src/rectify).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "diastereo/rectify/rectify.hpp"

namespace diastereo::rectify::detail {

// The q-quantile (0 ≤ q ≤ 1) by linear interpolation between order statistics; 0 when empty.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double frac = pos - double(i);
  return i + 1 < v.size() ? v[i] + frac * (v[i + 1] - v[i]) : v[i];
}

inline ResidualStats residual_stats(const std::vector<double>& v) {
  ResidualStats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.median = quantile(v, 0.5);
  std::vector<double> dev, mag;
  for (double x : v) dev.push_back(std::abs(x - s.median)), mag.push_back(std::abs(x));
  s.mad = quantile(dev, 0.5);
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  s.p99_abs = quantile(mag, 0.99);
  return s;
}

// The canvas grown by ⌈d_max⌉ columns on the left (RectifyOptions::extend_left).
Rectification extended_left(Rectification r);

}  // namespace diastereo::rectify::detail
