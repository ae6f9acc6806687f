#include "diastereo/eval/dsm_comparison.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace diastereo::eval {
namespace {

double sorted_quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  return sorted[static_cast<std::size_t>(q * double(sorted.size() - 1))];
}

}  // namespace

DsmComparison compare_dsms(const ImageF& a, const ImageF& b, double far_m) {
  DsmComparison c;
  std::vector<double> abs;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    const bool fa = std::isfinite(a.data()[i]), fb = std::isfinite(b.data()[i]);
    c.only_a += fa && !fb, c.only_b += fb && !fa;
    if (!fa || !fb) continue;
    const double d = double(a.data()[i]) - b.data()[i];
    ++c.both, c.mean += d, c.mae += std::abs(d), c.far += std::abs(d) > far_m;
    abs.push_back(std::abs(d));
  }
  if (c.both) {
    c.mean /= double(c.both);
    c.mae /= double(c.both);
    std::sort(abs.begin(), abs.end());
    c.median_abs = sorted_quantile(abs, 0.5);
    c.p90_abs = sorted_quantile(abs, 0.9);
    c.p99_abs = sorted_quantile(abs, 0.99);
  }
  return c;
}

}  // namespace diastereo::eval
