#pragma once
// The 3D isolated-point filter of s2p (docs/design/s2p-behaviour.md §5.3), on the rectified grid: a
// point with fewer than `min_count` points (itself included) within `radius_m` in 3D, searched in a
// (2p+1)² window with p = ceil(radius / gsd), is rejected; then, until nothing changes, a
// rejected point with a kept 8-neighbour closer than the radius is restored ("mercy" pass).

#include <cstdint>

#include "diastereo/core/execution.hpp"
#include "diastereo/triangulate/heights.hpp"

namespace diastereo::triangulate {

struct IsolatedPointFilter {
  double radius_m = 0;  // 0: off
  int min_count = 0;
  double gsd_m = 0;  // ground distance between grid neighbours; 0: measured on the points
};

// Median horizontal distance between horizontally adjacent points; 0 when there are none.
double grid_gsd(const RectifiedPoints& points);

// Sets the rejected points to NaN (height, x, y) and returns how many there were.
std::int64_t remove_isolated_points(RectifiedPoints& points, const IsolatedPointFilter& filter,
                                    const Execution& execution = {});

}  // namespace diastereo::triangulate
