#pragma once
// Per-cell aggregation of points onto a Grid (plyflatten's rasterize_cloud,
// docs/design/s2p-behaviour.md §6.2), streaming: points are added chunk by chunk, memory is bounded
// by the grid (and, for the median only, by 12 bytes per point that reaches the grid).

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "diastereo/core/image.hpp"
#include "diastereo/core/names.hpp"
#include "diastereo/dsm/grid.hpp"

namespace diastereo::dsm {

// max: the paper's evaluation and s2p-hd (a z-buffer: the highest surface wins); mean: s2p
// (Gaussian-weighted when sigma is finite); median and min: unweighted, like max.
enum class Aggregation { Max, Mean, Median, Min };
const NameTable<Aggregation>& aggregation_names();  // max, mean, median, min
inline const char* to_string(Aggregation a) {
  return aggregation_names().name(a).c_str();
}

struct AccumulateOptions {
  Aggregation aggregation = Aggregation::Max;
  // Each point also reaches the (2R+1)² cells around its own (plyflatten's dsm_radius).
  int radius = 0;
  // Weight exp(−d²/2σ²) of a point in the mean, d = its distance in CRS units to the cell centre;
  // infinity (plyflatten's None) gives weight 1. Max, min and median are unweighted.
  double sigma = std::numeric_limits<double>::infinity();
};
void check_options(const AccumulateOptions& options);  // Error(Usage)

// Bytes per cell, and per point reaching a cell (median), that an accumulator needs.
std::size_t bytes_per_cell(const AccumulateOptions& options);
std::size_t bytes_per_point(const AccumulateOptions& options);

class Accumulator {
 public:
  Accumulator(const Grid& grid, const AccumulateOptions& options);

  // Adds n points (x, y, z interleaved, in the grid's CRS). Points with a non-finite coordinate
  // are skipped; so are points that reach no cell. Returns how many reached at least one cell.
  // Rows of the grid are split between the OpenMP threads; every cell sees its points in input
  // order, so the result does not depend on the thread count.
  std::size_t add(const double* xyz, std::size_t n);
  std::size_t add(const std::vector<double>& xyz) { return add(xyz.data(), xyz.size() / 3); }

  // The aggregated heights, NaN where no point arrived. Call once, after the last add().
  ImageF finish();
  // How many points reached each cell (splatted points count in every cell they reach).
  // Valid after finish().
  const Image<std::uint32_t>& counts() const { return counts_; }
  const Grid& grid() const { return grid_; }

 private:
  struct ExtremeCell {
    float z;
    std::uint32_t count;
  };
  struct MeanCell {
    double sum_wz;
    float sum_w;  // only with a finite sigma; otherwise the count is the sum of weights
    std::uint32_t count;
  };
  struct Entry {
    std::uint32_t cell;
    float z;
  };
  // Adds the points whose cells lie in rows [first_row, end_row); returns how many of them
  // have their own (clamped) row there, so that each reaching point is counted once.
  std::size_t add_rows(const double* xyz, std::size_t n, int first_row, int end_row,
                       std::vector<Entry>& entries);

  Grid grid_;
  AccumulateOptions options_;
  double inv_two_sigma2_ = 0;  // 1/(2σ²); 0 when σ is infinite
  Image<std::uint32_t> counts_;
  // One record per cell, so that a point costs one cache miss (points arrive in any order).
  std::vector<ExtremeCell> extreme_;  // max or min
  std::vector<MeanCell> mean_;
  std::vector<std::vector<Entry>> entries_;  // median: per row band, one per (point, cell)
};

}  // namespace diastereo::dsm
