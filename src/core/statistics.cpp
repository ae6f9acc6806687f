#include "diastereo/core/statistics.hpp"

#include <algorithm>
#include <cmath>

namespace diastereo {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double upper = v[mid];
  if (v.size() % 2) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + mid));
}

double scaled_mad(std::vector<double> v) {
  const double m = median(v);
  for (double& x : v) x = std::abs(x - m);
  return 1.4826 * median(std::move(v));
}

}  // namespace diastereo
