#pragma once
// A correspondence between two images, in full-image pixel coordinates (docs/architecture.md §3:
// integers at pixel centres).

#include <vector>

#include "diastereo/core/geometry.hpp"

namespace diastereo::match {

struct Match {
  Point2 left, right;
  double score = 0;  // method-specific confidence (higher is better); 0 for virtual matches
};

using Matches = std::vector<Match>;

}  // namespace diastereo::match
