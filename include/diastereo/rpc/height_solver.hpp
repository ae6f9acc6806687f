#pragma once
// Height of one correspondence through two RPCs: the iterative linearisation along the epipolar
// curve of docs/design/s2p-behaviour.md §5.1 (s2p's rpc_height). The left pixel p stays fixed; its
// line of sight, seen in the right image, is the epipolar curve h ↦ proj_R(loc_L(p, h)). Each
// iteration replaces the curve by its tangent at the current height and moves to the foot of the
// perpendicular from q. The tangent is the analytic derivative (both RPCs' Jacobians) instead of
// s2p's 1 m finite difference: the same fixed point to ~1e-9 m, and one localization per
// iteration instead of two.

#include <limits>

#include "diastereo/core/geometry.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::rpc {

struct HeightSolverOptions {
  double tolerance_m = 1e-5;  // stop when the height update is below this
  int max_iterations = 100;
};

struct HeightSolution {
  double h = std::numeric_limits<double>::quiet_NaN();               // metres above the ellipsoid
  double lon = std::numeric_limits<double>::quiet_NaN(), lat = lon;  // loc_L(p, h), degrees
  // Distance in right-image pixels from q to the epipolar curve at h: how far the
  // correspondence is from being geometrically possible.
  double epipolar_error_px = std::numeric_limits<double>::quiet_NaN();
  int iterations = 0;
  bool converged = false;
};

// Where to start: a height and, optionally, the ground position of a nearby solution (a
// neighbouring pixel), which only saves iterations.
struct HeightStart {
  double h = 0;
  double lon = std::numeric_limits<double>::quiet_NaN(), lat = lon;
};

// `p` in the left image, `q` in the right image (full-image pixels, docs/architecture.md §3).
// Never throws: a point whose localization or iteration fails has converged = false and NaN h.
HeightSolution solve_height(const RpcModel& left, const RpcModel& right, const Point2& p,
                            const Point2& q, const HeightStart& start,
                            const HeightSolverOptions& options = {});

}  // namespace diastereo::rpc
