#include "diastereo/stereo/filters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/simd.hpp"

namespace diastereo::stereo {
namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Insertion sort: at most nine values, and no std::sort false positive of GCC's -Warray-bounds.
void sort_small(float* v, int n) {
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && v[j - 1] > v[j]; --j) std::swap(v[j - 1], v[j]);
}
}  // namespace

namespace {

// Median of the finite values around (x, y), any number of them.
float median_of_finite(const ImageF& in, int x, int y) {
  std::array<float, 9> values;
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= in.width() || yy >= in.height()) continue;
      const float v = in(xx, yy);
      if (std::isfinite(v)) values[n++] = v;
    }
  sort_small(values.data(), n);
  return n % 2 ? values[n / 2] : 0.5f * (values[n / 2 - 1] + values[n / 2]);
}

// Sixteen pixels' values in one generic vector (GCC lowers it to the registers of the copy of
// the call tree it runs in: core/simd.hpp), and their lanes' masks.
typedef float Floats __attribute__((vector_size(64)));
typedef std::int32_t Ints __attribute__((vector_size(64)));
constexpr int kLanes = 16;

// Sorts nine values in every lane with a 25-comparator network (Knuth, TAOCP vol. 3, §5.3.4):
// no branch. The compare-and-select is exact on every instruction set.
void sort9(Floats* v) {
  constexpr int kPairs[25][2] = {{0, 1}, {3, 4}, {6, 7}, {1, 2}, {4, 5}, {7, 8}, {0, 1},
                                 {3, 4}, {6, 7}, {0, 3}, {3, 6}, {0, 3}, {1, 4}, {4, 7},
                                 {1, 4}, {2, 5}, {5, 8}, {2, 5}, {1, 3}, {5, 7}, {2, 6},
                                 {4, 6}, {2, 4}, {2, 3}, {5, 6}};
  for (const auto& p : kPairs) {
    const Floats a = v[p[0]], b = v[p[1]];
    const Ints b_lower = b < a;
    v[p[0]] = b_lower ? b : a;
    v[p[1]] = b_lower ? a : b;
  }
}

// −1 in the lanes that hold a finite value (exponent not all ones), 0 for NaN and ±inf.
Ints finite_lanes(Floats a) {
  Ints bits;
  std::memcpy(&bits, &a, sizeof bits);
  return (bits & 0x7fffffff) < 0x7f800000;
}

// Row y of the median of the finite values around each pixel (median_of_finite), for any
// number of them, sixteen pixels at a time: a non-finite value sorts as +inf, so the n finite
// ones come first and their median is the middle one (n odd) or the mean of the middle two —
// median_of_finite's values, bit for bit, without its branches (they cost more than the sort
// next to holes, where most valid pixels are). The columns left over take the general path.
void median_row(const ImageF& in, int y, ImageF& out) {
  const int w = in.width();
  const float* rows[3] = {&in(0, y - 1), &in(0, y), &in(0, y + 1)};
  float* dst = &out(0, y);
  const Floats inf = Floats{} + std::numeric_limits<float>::infinity();
  const Floats nan = Floats{} + kNaN;
  int x0 = 1;
  for (; x0 + kLanes < w; x0 += kLanes) {
    Floats v[9];
    Ints n = Ints{};
    for (int r = 0; r < 3; ++r)
      for (int dx = -1; dx <= 1; ++dx) {
        Floats a;
        std::memcpy(&a, rows[r] + x0 + dx, sizeof a);
        const Ints finite = finite_lanes(a);
        n -= finite;
        v[3 * r + dx + 1] = finite ? a : inf;
      }
    sort9(v);
    const Ints lower_rank = (n - 1) >> 1, upper_rank = n >> 1;  // (n − 1) / 2 and n / 2
    Floats lower = v[0], upper = v[0];
    for (int i = 1; i < 9; ++i) {
      lower = lower_rank == i ? v[i] : lower;
      upper = upper_rank == i ? v[i] : upper;
    }
    const Floats median = (n & 1) != 0 ? upper : 0.5f * (lower + upper);
    Floats centre;
    std::memcpy(&centre, rows[1] + x0, sizeof centre);
    const Floats result = finite_lanes(centre) ? median : nan;
    std::memcpy(dst + x0, &result, sizeof result);
  }
  for (int x = 0; x < w; x = x == 0 ? x0 : x + 1)
    if (std::isfinite(in(x, y))) out(x, y) = median_of_finite(in, x, y);
}

// The threads a filter runs on, as everywhere: 0 means all (Execution::resolved_threads).
int team(int threads) {
  return Execution{threads, nullptr}.resolved_threads();
}

}  // namespace

ImageF median3x3(const ImageF& in, int threads) {
  const int w = in.width(), h = in.height();
  ImageF out(w, h, 1, kNaN);
#pragma omp parallel num_threads(team(threads))
  {
#pragma omp for schedule(static)
    for (int y = 0; y < h; ++y) {
      if (y == 0 || y == h - 1) {
        for (int x = 0; x < w; ++x)
          if (std::isfinite(in(x, y))) out(x, y) = median_of_finite(in, x, y);
        continue;
      }
      with_simd([&] { median_row(in, y, out); });
    }
  }
  return out;
}

std::size_t left_right_check(ImageF& left, const ImageF& right, double tau, int threads) {
  std::size_t rejected = 0;
  const int w = left.width();
#pragma omp parallel for schedule(static) reduction(+ : rejected) num_threads(team(threads))
  for (int y = 0; y < left.height(); ++y)
    for (int u = 0; u < w; ++u) {
      const float d = left(u, y);
      if (!std::isfinite(d)) continue;
      const long xr = std::lround(u - d);
      const bool inside = xr >= 0 && xr < w;
      const float back = inside ? right(static_cast<int>(xr), y) : kNaN;
      if (!std::isfinite(back) || std::abs(xr + back - u) > tau) {
        left(u, y) = kNaN;
        ++rejected;
      }
    }
  return rejected;
}

namespace {

// The speckle filter's regions are the connected components of the graph whose edges join
// 4-neighbours that are both finite and at most max_difference apart: a union-find over that
// graph finds the same regions as a flood fill, whatever order it joins them in, so the bands
// of rows can be joined on separate threads and then stitched along their first rows. Each
// root counts its region's pixels as they join, so the sizes need no pass of their own (a
// serial one was most of the filter's time on two threads). Entries exist for the pixels
// made only: the arrays are not cleared.
class Regions {
 public:
  explicit Regions(std::size_t n) : parent_(new int[n]), size_(new int[n]) {}

  void make(int p) { parent_[p] = p, size_[p] = 1; }

  int find(int p) {
    while (parent_[p] != p) {
      parent_[p] = parent_[parent_[p]];  // path halving
      p = parent_[p];
    }
    return p;
  }

  // find without the halving: it writes nothing, so that threads may share it once the
  // regions are joined.
  int root(int p) const {
    while (parent_[p] != p) p = parent_[p];
    return p;
  }
  int size_of_root(int r) const { return size_[r]; }

  void join(int a, int b) {
    a = find(a), b = find(b);
    if (a == b) return;
    // The smaller index becomes the root, so that every region's root is its first pixel.
    if (a > b) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }

 private:
  std::unique_ptr<int[]> parent_, size_;
};

}  // namespace

std::size_t remove_speckles(ImageF& disparity, int max_size, double max_difference, int threads) {
  if (max_size <= 0) return 0;
  const int w = disparity.width(), h = disparity.height();
  const float* d = disparity.data();
  const auto together = [&](int a, int b) {
    return std::isfinite(d[b]) && std::abs(d[a] - d[b]) <= max_difference;
  };
  Regions regions(static_cast<std::size_t>(w) * h);
  const int team_size = std::min(team(threads), std::max(1, h / 16));
  const auto band_start = [&](int band) {
    return static_cast<int>(std::int64_t(h) * band / team_size);
  };
  // Each band joins only its own pixels: the threads never touch the same entries.
#pragma omp parallel for schedule(static) num_threads(team_size)
  for (int band = 0; band < team_size; ++band)
    for (int y = band_start(band); y < band_start(band + 1); ++y)
      for (int x = 0; x < w; ++x) {
        const int p = y * w + x;
        if (!std::isfinite(d[p])) continue;
        regions.make(p);
        if (x > 0 && together(p, p - 1)) regions.join(p, p - 1);
        if (y > band_start(band) && together(p, p - w)) regions.join(p, p - w);
      }
  for (int band = 1; band < team_size; ++band) {
    const int y = band_start(band);
    for (int x = 0; x < w; ++x) {
      const int p = y * w + x;
      if (std::isfinite(d[p]) && together(p, p - w)) regions.join(p, p - w);
    }
  }
  std::size_t removed = 0;
#pragma omp parallel for schedule(static) reduction(+ : removed) num_threads(team_size)
  for (int p = 0; p < w * h; ++p)
    if (std::isfinite(d[p]) && regions.size_of_root(regions.root(p)) <= max_size) {
      disparity.data()[p] = kNaN;
      ++removed;
    }
  return removed;
}

std::size_t reject_unmatched(ImageF& disparity, const ImageU8& right_valid, int threads) {
  std::size_t rejected = 0;
  const int w = disparity.width();
#pragma omp parallel for schedule(static) reduction(+ : rejected) num_threads(team(threads))
  for (int y = 0; y < disparity.height(); ++y)
    for (int u = 0; u < w; ++u) {
      const float d = disparity(u, y);
      if (!std::isfinite(d)) continue;
      const long xr = std::lround(u - d);
      if (xr < 0 || xr >= w || !right_valid(static_cast<int>(xr), y)) {
        disparity(u, y) = kNaN;
        ++rejected;
      }
    }
  return rejected;
}

namespace {

// Whether finite d is a rim: the nearest finite pixel before it on its line, `distance` px
// away (previous NaN: none), is at most reach + 1 px back and more than `jump` below it.
// Written as distance − 1 <= reach: reach + 1 would overflow at INT_MAX.
bool is_rim(float d, float previous, int distance, double jump, int reach) {
  return std::isfinite(previous) && distance - 1 <= reach && double(d) > double(previous) + jump;
}

// Marks the rims of one row; `backwards` scans it from its end.
void mark_rims_on_row(const float* row, int n, bool backwards, double jump, int reach,
                      unsigned char* marks) {
  float previous = kNaN;
  int previous_at = 0;
  for (int k = 0; k < n; ++k) {
    const int i = backwards ? n - 1 - k : k;
    const float d = row[i];
    if (!std::isfinite(d)) continue;
    if (is_rim(d, previous, std::abs(i - previous_at), jump, reach)) marks[i] = 1;
    previous = d;
    previous_at = i;
  }
}

// The same test down (or up) the columns [x0, x1) at once, row after row: memory is read in
// order, where walking one column at a time strides the whole image per column (2.7 ms of a
// 634 × 636 map, against 0.9 for its rows).
void mark_rims_on_columns(const ImageF& disparity, int x0, int x1, bool backwards, double jump,
                          int reach, std::vector<unsigned char>& marks) {
  const int w = disparity.width(), h = disparity.height();
  std::vector<float> previous(x1 - x0, kNaN);  // per column of the band
  std::vector<int> previous_at(x1 - x0, 0);
  for (int k = 0; k < h; ++k) {
    const int y = backwards ? h - 1 - k : k;
    const float* row = disparity.data() + std::ptrdiff_t(y) * w;
    unsigned char* row_marks = marks.data() + std::ptrdiff_t(y) * w;
    for (int x = x0; x < x1; ++x) {
      const float d = row[x];
      if (!std::isfinite(d)) continue;
      const int c = x - x0;
      if (is_rim(d, previous[c], std::abs(y - previous_at[c]), jump, reach)) row_marks[x] = 1;
      previous[c] = d;
      previous_at[c] = y;
    }
  }
}

}  // namespace

std::size_t reject_foreground_rims(ImageF& disparity, double jump, int reach, int threads) {
  if (!(jump > 0)) return 0;
  const int w = disparity.width(), h = disparity.height();
  std::vector<unsigned char> marks(disparity.size(), 0);
  const float* data = disparity.data();
  // Each thread marks whole rows, then whole bands of columns: no two write the same mark.
  // A band of 64 columns keeps a row's share one cache line of marks.
  const int bands = (w + 63) / 64;
#pragma omp parallel num_threads(team(threads))
  {
#pragma omp for schedule(static)
    for (int y = 0; y < h; ++y)
      for (bool backwards : {false, true})
        mark_rims_on_row(data + std::ptrdiff_t(y) * w, w, backwards, jump, reach,
                         marks.data() + std::ptrdiff_t(y) * w);
#pragma omp for schedule(static)
    for (int b = 0; b < bands; ++b)
      for (bool backwards : {false, true})
        mark_rims_on_columns(disparity, 64 * b, std::min(w, 64 * (b + 1)), backwards, jump, reach,
                             marks);
  }
  // Applied after all four scans, so that a removed rim does not expose the next pixel.
  std::size_t rejected = 0;
  const auto n = static_cast<std::ptrdiff_t>(marks.size());
#pragma omp parallel for schedule(static) reduction(+ : rejected) num_threads(team(threads))
  for (std::ptrdiff_t i = 0; i < n; ++i)
    if (marks[i]) disparity.data()[i] = kNaN, ++rejected;
  return rejected;
}

}  // namespace diastereo::stereo
