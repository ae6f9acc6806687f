#include "diastereo/eval/resample.hpp"

#include <cmath>

#include "diastereo/io/crs.hpp"

namespace diastereo::eval {

namespace {

bool same_crs(const Grid& a, const Grid& b) {
  return (a.epsg && b.epsg) ? *a.epsg == *b.epsg : a.crs == b.crs;
}

float bilinear_or_nan(const ImageF& img, double x, double y) {
  const int c = static_cast<int>(std::floor(x)), r = static_cast<int>(std::floor(y));
  if (c < 0 || r < 0 || c + 1 >= img.width() || r + 1 >= img.height()) return NAN;
  const double fx = x - c, fy = y - r;
  const double top = (1 - fx) * img(c, r) + fx * img(c + 1, r);
  const double bottom = (1 - fx) * img(c, r + 1) + fx * img(c + 1, r + 1);
  return static_cast<float>((1 - fy) * top + fy * bottom);  // NaN spreads on its own
}

}  // namespace

Resampled resample_to_grid(const ImageF& source, const Grid& source_grid, const Grid& target) {
  Resampled out;
  if (source_grid.same_as(target)) {
    out.values = source, out.method = "identity";
    out.overlap_cells = static_cast<long>(source.size());
    return out;
  }
  const bool reproject = !same_crs(source_grid, target);
  out.method = reproject ? "bilinear" : "nearest";
  out.values = ImageF(target.width, target.height, 1, NAN);
  const io::CrsTransform to_source(reproject ? target.crs : "EPSG:4326",
                                   reproject ? source_grid.crs : "EPSG:4326");
  long overlap = 0;
#pragma omp parallel for schedule(static) reduction(+ : overlap)
  for (int r = 0; r < target.height; ++r)
    for (int c = 0; c < target.width; ++c) {
      Point2 p = target.cell_centre(c, r);
      if (reproject && !to_source.forward(p.x, p.y)) continue;
      const Point2 q = source_grid.to_pixel(p.x, p.y);
      if (!(q.x >= -0.5 && q.y >= -0.5 && q.x < source.width() - 0.5 &&
            q.y < source.height() - 0.5))
        continue;
      ++overlap;
      if (reproject) {
        out.values(c, r) = bilinear_or_nan(source, q.x, q.y);
      } else {
        // The cell containing the centre (floor of the corner-based index).
        out.values(c, r) = source(static_cast<int>(std::floor(q.x + 0.5)),
                                  static_cast<int>(std::floor(q.y + 0.5)));
      }
    }
  out.overlap_cells = overlap;
  return out;
}

}  // namespace diastereo::eval
