// dsm_compare A.tif B.tif [FAR_M]: a DSM A against a reference DSM B on the same grid (e.g. a
// run with "dsm": {"like": B}). Prints one line: common cells, mean (A − B), MAE, median, p90
// and p99 of |A − B|, the share of B's cells A covers, A's valid cells against B's, and the
// share of common cells farther than FAR_M (default 1 m). The statistics are the e2e tests' own
// (tests/support).

#include <cstdio>
#include <exception>
#include <string>

#include "diastereo/eval/dsm_comparison.hpp"
#include "diastereo/io/raster.hpp"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: dsm_compare A.tif B.tif [FAR_M]\n");
    return 2;
  }
  try {
    const diastereo::ImageF a = diastereo::io::read_raster(argv[1]);
    const diastereo::ImageF b = diastereo::io::read_raster(argv[2]);
    if (a.width() != b.width() || a.height() != b.height()) {
      std::fprintf(stderr, "error: %s is %dx%d, %s is %dx%d: not the same grid\n", argv[1],
                   a.width(), a.height(), argv[2], b.width(), b.height());
      return 3;
    }
    const double far_m = argc == 4 ? std::stod(argv[3]) : 1.0;
    const diastereo::eval::DsmComparison c = diastereo::eval::compare_dsms(a, b, far_m);
    std::printf(
        "cells %zu  mean %+.3f  mae %.3f  median %.3f  p90 %.3f  p99 %.3f  covered %.1f%%  "
        "valid %.1f%%  far %.2f%%\n",
        c.both, c.mean, c.mae, c.median_abs, c.p90_abs, c.p99_abs, 100 * c.covered(),
        100 * c.valid_ratio(), c.both ? 100.0 * double(c.far) / double(c.both) : 0.0);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
