#pragma once
// Small DSMs with structure for the evaluation tests: gentle relief plus rectangular
// "buildings" of random heights (a fixed seed), so that NCC has a clear optimum.

#include <cmath>
#include <random>

#include "diastereo/core/image.hpp"
#include "diastereo/eval/grid.hpp"

namespace diastereo::eval::test {

inline ImageF town_dsm(int width, int height, unsigned seed = 7) {
  ImageF dsm(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      dsm(x, y) = static_cast<float>(-25 + 2 * std::sin(x / 23.0) + 1.5 * std::cos(y / 31.0));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> px(0, width - 1), py(0, height - 1), side(4, 18);
  std::uniform_real_distribution<float> tall(3, 25);
  for (int b = 0; b < width * height / 500; ++b) {
    const int x0 = px(rng), y0 = py(rng), w = side(rng), h = side(rng);
    const float z = tall(rng);
    for (int y = y0; y < std::min(height, y0 + h); ++y)
      for (int x = x0; x < std::min(width, x0 + w); ++x) dsm(x, y) += z;
  }
  return dsm;
}

// pred(x, y) = dsm(x − dx, y − dy) + dz, NaN where that falls outside: registration must find
// (dx, dy) and −dz.
inline ImageF shifted(const ImageF& dsm, int dx, int dy, float dz) {
  ImageF out(dsm.width(), dsm.height(), 1, NAN);
  for (int y = 0; y < dsm.height(); ++y)
    for (int x = 0; x < dsm.width(); ++x) {
      const int sx = x - dx, sy = y - dy;
      if (sx >= 0 && sy >= 0 && sx < dsm.width() && sy < dsm.height()) out(x, y) = dsm(sx, sy) + dz;
    }
  return out;
}

inline Grid utm_grid(int width, int height, double gsd = 0.5) {
  Grid g;
  g.width = width, g.height = height;
  g.geotransform = {435000, gsd, 0, 3354000, 0, -gsd};
  g.epsg = 32617, g.crs = "EPSG:32617";
  return g;
}

}  // namespace diastereo::eval::test
