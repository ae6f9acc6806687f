#pragma once
// Two DSMs on the same grid, cell by cell: how many cells each has, and the statistics of their
// difference on the cells both have. The e2e tests and bench/dsm_compare share it, so that a
// figure quoted in a note is computed exactly as the test that guards it.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "diastereo/core/image.hpp"

namespace diastereo::test {

struct Comparison {
  std::size_t both = 0, only_a = 0, only_b = 0, far = 0;  // far: |a − b| > far_m
  double mean = 0, mae = 0, median_abs = 0, p90_abs = 0, p99_abs = 0;
  // The share of b's valid cells that a has too (a's completeness against the reference b).
  double covered() const { return both + only_b ? double(both) / double(both + only_b) : 0.0; }
  // a's valid cells against b's: how complete a is relative to b, wherever the cells lie.
  double valid_ratio() const {
    return both + only_b ? double(both + only_a) / double(both + only_b) : 0.0;
  }
};

inline double sorted_quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  return sorted[static_cast<std::size_t>(q * double(sorted.size() - 1))];
}

// a and b must have the same size (a mismatch compares the common prefix and is the caller's
// test failure to report).
inline Comparison compare_dsms(const ImageF& a, const ImageF& b, double far_m = 1.0) {
  Comparison c;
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

}  // namespace diastereo::test
