#include "diastereo/dsm/accumulate.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"

namespace diastereo::dsm {

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kMaxRadius = 100;
}  // namespace

const NameTable<Aggregation>& aggregation_names() {
  static const NameTable<Aggregation> names("aggregation", {{Aggregation::Max, "max"},
                                                            {Aggregation::Mean, "mean"},
                                                            {Aggregation::Median, "median"},
                                                            {Aggregation::Min, "min"}});
  return names;
}

void check_options(const AccumulateOptions& options) {
  if (options.radius < 0 || options.radius > kMaxRadius)
    throw_usage_error("radius must be from 0 to ", kMaxRadius, " cells, got ", options.radius);
  if (!(options.sigma > 0))
    throw_usage_error("sigma must be positive (or inf for equal weights), got ", options.sigma);
}

std::size_t bytes_per_cell(const AccumulateOptions& options) {
  const std::size_t counts = sizeof(std::uint32_t), result = sizeof(float);
  switch (options.aggregation) {
    case Aggregation::Max:
    case Aggregation::Min: return 8 + counts + result;
    case Aggregation::Mean: return 16 + counts + result;
    case Aggregation::Median: return counts + 2 * sizeof(std::uint32_t) + result;
  }
  return 0;
}

std::size_t bytes_per_point(const AccumulateOptions& options) {
  // An (cell, z) entry, then z again once sorted by cell.
  return options.aggregation == Aggregation::Median ? 8 + 4 : 0;
}

Accumulator::Accumulator(const Grid& grid, const AccumulateOptions& options)
    : grid_(grid), options_(options) {
  check_options(options);
  check_grid_size(grid.width, grid.height);
  if (std::isfinite(options.sigma)) inv_two_sigma2_ = 1.0 / (2 * options.sigma * options.sigma);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  switch (options.aggregation) {
    case Aggregation::Max: extreme_.assign(grid.cells(), {-kInf, 0}); break;
    case Aggregation::Min: extreme_.assign(grid.cells(), {kInf, 0}); break;
    case Aggregation::Mean: mean_.assign(grid.cells(), {0.0, 0.f, 0}); break;
    case Aggregation::Median:
      counts_ = Image<std::uint32_t>(grid.width, grid.height, 1, 0);
      entries_.resize(static_cast<std::size_t>(std::clamp(omp_get_max_threads(), 1, grid.height)));
      break;
  }
}

std::size_t Accumulator::add_rows(const double* xyz, std::size_t n, int first_row, int end_row,
                                  std::vector<Entry>& entries) {
  const std::int64_t w = grid_.width, h = grid_.height, r = options_.radius;
  const Aggregation aggregation = options_.aggregation;
  std::size_t reached = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    const std::int64_t row = grid_.row_of(y);
    if (row + r < first_row || row - r >= end_row || row < -r || row >= h + r) continue;
    const std::int64_t col = grid_.col_of(x);
    if (col < -r || col >= w + r) continue;
    const std::int64_t own_row = std::clamp<std::int64_t>(row, 0, h - 1);
    reached += own_row >= first_row && own_row < end_row;
    const float zf = static_cast<float>(z);
    for (std::int64_t j = std::max<std::int64_t>(first_row, row - r);
         j <= std::min<std::int64_t>(end_row - 1, row + r); ++j)
      for (std::int64_t c = std::max<std::int64_t>(0, col - r); c <= std::min(w - 1, col + r);
           ++c) {
        const std::size_t cell = static_cast<std::size_t>(j * w + c);
        switch (aggregation) {
          case Aggregation::Max:
            extreme_[cell].z = std::max(extreme_[cell].z, zf);
            ++extreme_[cell].count;
            break;
          case Aggregation::Min:
            extreme_[cell].z = std::min(extreme_[cell].z, zf);
            ++extreme_[cell].count;
            break;
          case Aggregation::Mean: {
            MeanCell& m = mean_[cell];
            ++m.count;
            if (inv_two_sigma2_ > 0) {
              const Point2 centre = grid_.cell_centre(static_cast<int>(c), static_cast<int>(j));
              const double dx = x - centre.x, dy = y - centre.y;
              const double weight = std::exp(-(dx * dx + dy * dy) * inv_two_sigma2_);
              m.sum_wz += weight * z;
              m.sum_w += static_cast<float>(weight);
            } else {
              m.sum_wz += z;
            }
            break;
          }
          case Aggregation::Median:
            ++counts_.values()[cell];
            entries.push_back({static_cast<std::uint32_t>(cell), zf});
            break;
        }
      }
  }
  return reached;
}

std::size_t Accumulator::add(const double* xyz, std::size_t n) {
  const int bands = entries_.empty() ? std::clamp(omp_get_max_threads(), 1, grid_.height)
                                     : static_cast<int>(entries_.size());
  std::vector<Entry> unused;
  std::size_t reached = 0;
#pragma omp parallel for schedule(static, 1) reduction(+ : reached) num_threads(bands)
  for (int band = 0; band < bands; ++band) {
    const int first = static_cast<int>(std::int64_t{grid_.height} * band / bands);
    const int end = static_cast<int>(std::int64_t{grid_.height} * (band + 1) / bands);
    reached += add_rows(xyz, n, first, end, entries_.empty() ? unused : entries_[band]);
  }
  return reached;
}

namespace {

// numpy's median: the mean of the two middle values for an even count.
float median_of(float* first, float* last) {
  const std::size_t n = static_cast<std::size_t>(last - first);
  float* middle = first + n / 2;
  std::nth_element(first, middle, last);
  if (n % 2 == 1) return *middle;
  const float below = *std::max_element(first, middle);
  return static_cast<float>(0.5 * (double(below) + double(*middle)));
}

}  // namespace

ImageF Accumulator::finish() {
  ImageF out(grid_.width, grid_.height, 1, kNaN);
  std::vector<float>& values = out.values();
  if (options_.aggregation != Aggregation::Median) {
    counts_ = Image<std::uint32_t>(grid_.width, grid_.height, 1, 0);
    std::vector<std::uint32_t>& counts = counts_.values();
    if (!extreme_.empty()) {
      for (std::size_t i = 0; i < values.size(); ++i)
        if ((counts[i] = extreme_[i].count) > 0) values[i] = extreme_[i].z;
    } else {
      const bool weighted = inv_two_sigma2_ > 0;
      for (std::size_t i = 0; i < values.size(); ++i) {
        const MeanCell& m = mean_[i];
        const double sum_w = weighted ? double(m.sum_w) : double(m.count);
        if ((counts[i] = m.count) > 0 && sum_w > 0)
          values[i] = static_cast<float>(m.sum_wz / sum_w);
      }
    }
    extreme_ = {}, mean_ = {};
    return out;
  }
  // Counting sort of the entries by cell; each cell's entries come from one band, in input order.
  const std::vector<std::uint32_t>& counts = counts_.values();
  std::uint64_t total = 0;
  for (const std::vector<Entry>& band : entries_) total += band.size();
  if (total >= std::numeric_limits<std::uint32_t>::max())
    throw_resource_error("median aggregation: ", total, " point-cell values, above 2^32");
  std::vector<std::uint32_t> start(counts.size() + 1, 0);
  for (std::size_t i = 0; i < counts.size(); ++i) start[i + 1] = start[i] + counts[i];
  std::vector<float> sorted(start.back());
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::vector<Entry>& band : entries_) {
      for (const Entry& e : band) sorted[next[e.cell]++] = e.z;
      band = {};
    }
  }
  const std::ptrdiff_t cells = static_cast<std::ptrdiff_t>(values.size());
#pragma omp parallel for schedule(dynamic, 4096)
  for (std::ptrdiff_t i = 0; i < cells; ++i)
    if (counts[i] > 0)
      values[i] = median_of(sorted.data() + start[i], sorted.data() + start[i + 1]);
  return out;
}

}  // namespace diastereo::dsm
