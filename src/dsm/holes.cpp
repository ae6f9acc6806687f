// Small-hole filling from the lower rim (s2p-hd's descending Neumann interpolation,
// docs/design/s2p-behaviour.md §6.5).

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cmath>
#include <limits>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/fuse.hpp"

namespace diastereo::dsm {

namespace {

struct Hole {
  std::vector<int> cells;  // row-major indices
  bool touches_border = false;
};

// The 4-connected NaN region containing `seed`, marking its cells in `seen`.
Hole collect_hole(const ImageF& dsm, int seed, std::vector<char>& seen) {
  const int w = dsm.width(), h = dsm.height();
  Hole hole;
  hole.cells.push_back(seed);
  seen[seed] = 1;
  for (std::size_t k = 0; k < hole.cells.size(); ++k) {
    const int cell = hole.cells[k], x = cell % w, y = cell / w;
    if (x == 0 || y == 0 || x == w - 1 || y == h - 1) hole.touches_border = true;
    const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& [nx, ny] : neighbours) {
      if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
      const int next = ny * w + nx;
      if (!seen[next] && std::isnan(dsm.values()[next])) {
        seen[next] = 1;
        hole.cells.push_back(next);
      }
    }
  }
  return hole;
}

// Solves the discrete Laplace equation on the hole cells: hole–hole links always, hole–rim links
// (Dirichlet data) only where `keep_rim_link(rim value, hole cell)` says so.
template <class KeepLink>
Eigen::VectorXd solve_laplace(const ImageF& dsm, const std::vector<int>& cells,
                              const std::vector<int>& index, KeepLink keep_rim_link) {
  const int w = dsm.width();
  const int n = static_cast<int>(cells.size());
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const int cell = cells[i];
    const int neighbours[4] = {cell - 1, cell + 1, cell - w, cell + w};  // inside: no border
    double diagonal = 0;
    for (const int next : neighbours) {
      const float value = dsm.values()[next];
      if (std::isnan(value)) {
        entries.emplace_back(i, index[next], -1.0);
        diagonal += 1;
      } else if (keep_rim_link(value, i)) {
        rhs[i] += value;
        diagonal += 1;
      }
    }
    entries.emplace_back(i, i, diagonal);
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  if (solver.info() != Eigen::Success) throw_runtime_error("hole filling: singular system");
  return solver.solve(rhs);
}

void fill_hole(ImageF& dsm, const std::vector<int>& cells, std::vector<int>& index) {
  for (std::size_t i = 0; i < cells.size(); ++i) index[cells[i]] = static_cast<int>(i);
  const Eigen::VectorXd harmonic =
      solve_laplace(dsm, cells, index, [](float, int) { return true; });
  // A single empty cell is a gap between the points, not an occlusion beside a wall: it takes
  // the mean of its four neighbours. From the lower rim it came out 0.31 m low on the Pléiades
  // ROI against s2p's DSM (MAE 0.39 m on those cells, against 0.26 m for the mean), on rough
  // ground and vegetation (docs/design/dense-accuracy.md, "Foreground rims").
  if (cells.size() == 1) {
    dsm.values()[cells[0]] = static_cast<float>(harmonic[0]);
    return;
  }
  // The lowest rim cell always stays linked (the harmonic solution is above it), so the second
  // system is still positive definite.
  const Eigen::VectorXd lower =
      solve_laplace(dsm, cells, index, [&](float rim, int i) { return rim <= harmonic[i] + 1e-9; });
  for (std::size_t i = 0; i < cells.size(); ++i)
    dsm.values()[cells[i]] = static_cast<float>(lower[static_cast<Eigen::Index>(i)]);
}

}  // namespace

std::size_t fill_small_holes(ImageF& dsm, int max_area) {
  if (max_area < 0) throw_usage_error("fill_holes must be >= 0, got ", max_area);
  if (max_area == 0 || dsm.empty()) return 0;
  if (dsm.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw_usage_error("hole filling: the DSM has more than 2^31 cells");
  std::vector<char> seen(dsm.size(), 0);
  std::vector<int> index(dsm.size(), -1);
  std::vector<Hole> holes;
  for (int cell = 0; cell < static_cast<int>(dsm.size()); ++cell) {
    if (seen[cell] || !std::isnan(dsm.values()[cell])) continue;
    Hole hole = collect_hole(dsm, cell, seen);
    if (!hole.touches_border && hole.cells.size() <= static_cast<std::size_t>(max_area))
      holes.push_back(std::move(hole));
  }
  std::size_t filled = 0;
  // Holes are separated by finite cells, so filling one never changes another's rim.
  for (const Hole& hole : holes) {
    fill_hole(dsm, hole.cells, index);
    filled += hole.cells.size();
  }
  return filled;
}

}  // namespace diastereo::dsm
