#pragma once
// Affine epipolar geometry of a pair of RPC images: virtual correspondences from the RPCs
// (docs/design/rectification.md §2) and the affine fundamental matrix fitted to them (§3.1).

#include <span>

#include "diastereo/match/types.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::match {

// n × n × n virtual matches: cell centres of an n × n partition of `roi` (columns fastest,
// then rows, then heights) at n heights from h_min to h_max inclusive, each localized with the
// left RPC and projected into both. Points whose localization does not converge are left out.
Matches rpc_virtual_matches(const rpc::RpcModel& left, const rpc::RpcModel& right, const Box& roi,
                            double h_min, double h_max, int n = 10);

// a·x2 + b·y2 + c·x1 + d·y1 + e = 0 for a left point (x1, y1) and right point (x2, y2).
struct AffineFundamental {
  double a = 0, b = 0, c = 0, d = 0, e = 0;
};

// Gold-standard fit (Hartley & Zisserman Alg. 14.1) with the sign fixed so that d ≥ 0 (then
// c if d = 0), for deterministic rectifications (docs/design/rectification.md F13). Throws
// Error(Input) with fewer than 4 matches or a degenerate configuration.
AffineFundamental fit_affine_fundamental(std::span<const Match> matches);

// Distance in right-image pixels from the right point to the epipolar line of the left point.
double epipolar_distance(const AffineFundamental& f, const Match& m);

}  // namespace diastereo::match
