#pragma once
// The fast path of the triangulation: the epipolar curves of a rectified grid are smooth in
// (u, v) and in h, so they are computed exactly on a coarse lattice of nodes (every 16 px, at 4
// Chebyshev heights) and interpolated in between. For a node, each of x_R, y_R (the right-image
// point of the left line of sight) and E, N (its ground position in the output CRS) is the cubic
// in h through its 4 exact values; a pixel takes the bilinear mix of its 4 nodes' cubics. The
// height solve is then Newton on a cubic curve. Pixels whose solution leaves the lattice's
// height range, or whose nodes failed, go to the exact solver.

#include <array>
#include <optional>
#include <vector>

#include "diastereo/core/homography.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/triangulate/heights.hpp"

namespace diastereo::triangulate::detail {

struct CurvePoint {
  double h, x, y, epipolar_error_px;  // x, y in the output CRS
};

class EpipolarGrid {
 public:
  static constexpr int kSpacing = 16;

  // Nodes over the w×h rectified grid for heights [h_lo, h_hi], ground positions in EPSG:epsg
  // (known to PROJ: checked by the caller), computed on `threads` threads.
  EpipolarGrid(const PairGeometry& geometry, int width, int height, double h_lo, double h_hi,
               int epsg, int threads);

  // The height of rectified pixel (u, v) matching right-image point q; nothing when this pixel
  // needs the exact solver.
  std::optional<CurvePoint> solve(int u, int v, const Point2& q, double tolerance_m) const;

 private:
  using Cubic = std::array<double, 4>;  // in t = (2h − lo − hi)/(hi − lo)
  struct Node {
    Cubic xr, yr, e, n;
    bool valid = false;
  };
  Node exact_node(const PairGeometry& g, const Homography& left_inverse, double u, double v,
                  const io::CrsTransform& to_crs) const;
  const Node& node(int i, int j) const { return nodes_[std::size_t(j) * nodes_x_ + i]; }

  double lo_, hi_;
  int nodes_x_, nodes_y_;
  std::vector<double> node_u_, node_v_;
  std::vector<Node> nodes_;
};

}  // namespace diastereo::triangulate::detail
