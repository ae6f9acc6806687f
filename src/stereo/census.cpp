#include "diastereo/stereo/census.hpp"

#include <cmath>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/core/simd.hpp"

namespace diastereo::stereo {

int census_bits(const CensusWindow& window) {
  return window.width * window.height - 1;
}

void check_census_window(const CensusWindow& window) {
  const bool odd = window.width % 2 == 1 && window.height % 2 == 1;
  if (!odd || window.width < 3 || window.width > 9 || window.height < 3 || window.height > 7)
    throw_usage_error("census window ", window.width, "x", window.height,
                      " is not supported: give odd sizes, width 3 to 9 and height 3 to 7 "
                      "(e.g. 5x5, 7x5, 9x7)");
}

namespace {

// One row of codes. Each neighbour offset is one pass over the row, so the inner loop is a
// plain compare-and-or that the compiler vectorises; NaN compares false by IEEE rules, which
// gives the "NaN is never brighter" convention without a test.
void census_row(const ImageF& image, const CensusWindow& window, int y, std::uint64_t* codes) {
  const int w = image.width(), h = image.height();
  const int rx = window.width / 2, ry = window.height / 2;
  const float* centre = image.data() + static_cast<std::size_t>(y) * w;
  for (int x = 0; x < w; ++x) codes[x] = 0;
  int bit = 0;
  for (int dy = -ry; dy <= ry; ++dy) {
    for (int dx = -rx; dx <= rx; ++dx) {
      if (dx == 0 && dy == 0) continue;
      const int yy = y + dy;
      if (yy >= 0 && yy < h) {
        const float* row = image.data() + static_cast<std::size_t>(yy) * w;
        const int x0 = std::max(0, -dx), x1 = std::min(w, w - dx);
        for (int x = x0; x < x1; ++x)
          codes[x] |= static_cast<std::uint64_t>(row[x + dx] > centre[x]) << bit;
      }
      ++bit;
    }
  }
}

}  // namespace

CensusImage census_transform(const ImageF& image, const CensusWindow& window,
                             const Execution& execution) {
  check_census_window(window);
  const int w = image.width(), h = image.height();
  CensusImage out{Image<std::uint64_t>(w, h), ImageU8(w, h)};
  const int threads = execution.resolved_threads();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int y = 0; y < h; ++y) {
    with_simd([&] {
      census_row(image, window, y, out.codes.data() + static_cast<std::size_t>(y) * w);
      for (int x = 0; x < w; ++x) out.valid(x, y) = std::isfinite(image(x, y)) ? 1 : 0;
    });
  }
  return out;
}

}  // namespace diastereo::stereo
