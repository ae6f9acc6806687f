#pragma once
// Two DSMs on the same grid, cell by cell: how many cells each has, and the statistics of their
// difference on the cells both have. The end-to-end tests and bench/dsm_compare use it, so that
// a figure quoted in a note is computed exactly as the test that guards it.

#include <cstddef>

#include "diastereo/core/image.hpp"

namespace diastereo::eval {

struct DsmComparison {
  std::size_t both = 0, only_a = 0, only_b = 0, far = 0;  // far: |a − b| > far_m
  double mean = 0, mae = 0, median_abs = 0, p90_abs = 0, p99_abs = 0;
  // The share of b's valid cells that a has too (a's completeness against the reference b).
  double covered() const { return both + only_b ? double(both) / double(both + only_b) : 0.0; }
  // a's valid cells against b's: how complete a is relative to b, wherever the cells lie.
  double valid_ratio() const {
    return both + only_b ? double(both + only_a) / double(both + only_b) : 0.0;
  }
};

// a and b must have the same size (a mismatch compares the common prefix and is the caller's
// failure to report).
DsmComparison compare_dsms(const ImageF& a, const ImageF& b, double far_m = 1.0);

}  // namespace diastereo::eval
