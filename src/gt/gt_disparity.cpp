#include "diastereo/gt/gt_disparity.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"

namespace diastereo::gt {

using eval::Grid;

namespace {

// NaN unless the 4 pixels around (x, y), clamped to the image, are all finite (scipy's
// map_coordinates(order=1, mode='nearest') spreads NaN the same way).
double bilinear_nan_clamped(const ImageF& img, double x, double y) {
  const int w = img.width(), h = img.height();
  x = std::clamp(x, 0.0, double(w - 1)), y = std::clamp(y, 0.0, double(h - 1));
  const int c = std::min(static_cast<int>(x), std::max(w - 2, 0));
  const int r = std::min(static_cast<int>(y), std::max(h - 2, 0));
  const int c1 = std::min(c + 1, w - 1), r1 = std::min(r + 1, h - 1);
  const double a = img(c, r), b = img(c1, r), d = img(c, r1), e = img(c1, r1);
  if (!std::isfinite(a + b + d + e)) return NAN;
  const double fx = x - c, fy = y - r;
  return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * d + fx * e);
}

std::pair<double, double> finite_range(const ImageF& img) {
  double lo = INFINITY, hi = -INFINITY;
  for (float v : img.values())
    if (std::isfinite(v)) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
  return {lo, hi};
}

// DSM cells [c0, c1) × [r0, r1) whose ground the window can show: the window's corners
// localised at the DSM's lowest and highest heights, 2 cells of margin.
Window dsm_cells_for(const ImageF& dsm, const Grid& grid, const rpc::RpcModel& rpc,
                     const Window& window) {
  const auto [lo, hi] = finite_range(dsm);
  const Window all{0, 0, dsm.width(), dsm.height()};
  if (!(lo <= hi)) return {0, 0, 0, 0};
  const io::CrsTransform to_grid("EPSG:4326", grid.crs);
  double c0 = INFINITY, c1 = -INFINITY, r0 = INFINITY, r1 = -INFINITY;
  for (double px : {window.x - 0.5, window.x + window.width - 0.5})
    for (double py : {window.y - 0.5, window.y + window.height - 0.5})
      for (double h : {lo, hi}) {
        const rpc::Localization l = rpc::localize(rpc, {px, py}, h);
        double e = l.lon, n = l.lat;
        if (!l.converged || !to_grid.forward(e, n)) return all;
        const Point2 p = grid.to_pixel(e, n);
        c0 = std::min(c0, p.x), c1 = std::max(c1, p.x), r0 = std::min(r0, p.y),
        r1 = std::max(r1, p.y);
      }
  const int x0 = std::max(0, static_cast<int>(std::floor(c0)) - 2);
  const int y0 = std::max(0, static_cast<int>(std::floor(r0)) - 2);
  const int x1 = std::min(dsm.width(), static_cast<int>(std::ceil(c1)) + 3);
  const int y1 = std::min(dsm.height(), static_cast<int>(std::ceil(r1)) + 3);
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

// Longitude/latitude of the cell corners of `cells` ((w+1) × (h+1) lattice): the samples
// inside a cell interpolate them, which is exact to far below a millimetre over half a metre.
std::vector<Point2> corner_lonlat(const Grid& grid, const Window& cells) {
  const io::CrsTransform to_lonlat(grid.crs, "EPSG:4326");
  std::vector<Point2> out(static_cast<std::size_t>(cells.width + 1) * (cells.height + 1));
  for (int j = 0; j <= cells.height; ++j)
    for (int i = 0; i <= cells.width; ++i) {
      Point2 p = grid.cell_centre(cells.x + i - 0.5, cells.y + j - 0.5);
      to_lonlat.forward(p.x, p.y);
      out[static_cast<std::size_t>(j) * (cells.width + 1) + i] = p;
    }
  return out;
}

}  // namespace

Window left_window_for(const rectify::Rectification& r, std::array<int, 2> left_size, int margin) {
  const Homography inv = r.h_left.inverse();
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (double u : {-0.5, r.width - 0.5})
    for (double v : {-0.5, r.height - 0.5}) {
      const Point2 p = inv.apply({u, v});
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y),
      y1 = std::max(y1, p.y);
    }
  const int a = std::max(0, static_cast<int>(std::floor(x0)) - margin);
  const int b = std::max(0, static_cast<int>(std::floor(y0)) - margin);
  const int c = std::min(left_size[0], static_cast<int>(std::ceil(x1)) + margin + 1);
  const int d = std::min(left_size[1], static_cast<int>(std::ceil(y1)) + margin + 1);
  if (c <= a || d <= b) throw_input_error("the rectified canvas does not overlap the left image");
  return {a, b, c - a, d - b};
}

ProjectedDsm project_dsm(const ImageF& dsm, const Grid& grid, const rpc::RpcModel& rpc,
                         const Window& window, int upsample, const Execution& execution) {
  if (upsample < 1) throw_usage_error("the DSM upsampling factor must be >= 1, got ", upsample);
  ProjectedDsm out;
  out.window = window;
  out.height = ImageF(window.width, window.height, 1, NAN);
  const Window cells = dsm_cells_for(dsm, grid, rpc, window);
  if (cells.empty()) return out;
  const std::vector<Point2> corners = corner_lonlat(grid, cells);
  const int threads = execution.resolved_threads();
  std::vector<ImageF> buffers(threads, ImageF(window.width, window.height, 1, -INFINITY));
  std::vector<long> landed(threads, 0);
  ProgressCounter progress(execution.progress_sink(), static_cast<std::size_t>(cells.height),
                           "projecting the DSM");
  const int stride = cells.width + 1;
#pragma omp parallel for num_threads(threads) schedule(dynamic)
  for (int j = 0; j < cells.height; ++j) {
    ImageF& z = buffers[omp_get_thread_num()];
    long& count = landed[omp_get_thread_num()];
    for (int i = 0; i < cells.width; ++i) {
      const Point2* q = &corners[static_cast<std::size_t>(j) * stride + i];
      for (int sj = 0; sj < upsample; ++sj)
        for (int si = 0; si < upsample; ++si) {
          const double fx = (si + 0.5) / upsample, fy = (sj + 0.5) / upsample;
          // Continuous DSM coordinates (integers at cell centres) of the sample.
          const double h =
              bilinear_nan_clamped(dsm, cells.x + i + fx - 0.5, cells.y + j + fy - 0.5);
          if (!std::isfinite(h)) continue;
          const double lon = (1 - fy) * ((1 - fx) * q[0].x + fx * q[1].x) +
                             fy * ((1 - fx) * q[stride].x + fx * q[stride + 1].x);
          const double lat = (1 - fy) * ((1 - fx) * q[0].y + fx * q[1].y) +
                             fy * ((1 - fx) * q[stride].y + fx * q[stride + 1].y);
          const Point2 p = rpc::project(rpc, {lon, lat, h});
          if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
          const long x = std::lround(p.x) - window.x, y = std::lround(p.y) - window.y;
          if (x < 0 || y < 0 || x >= window.width || y >= window.height) continue;
          float& cell = z(static_cast<int>(x), static_cast<int>(y));
          cell = std::max(cell, static_cast<float>(h));
          ++count;
        }
    }
    progress.advance();
  }
  for (std::size_t k = 0; k < out.height.size(); ++k) {
    float best = -INFINITY;
    for (const ImageF& b : buffers) best = std::max(best, b.data()[k]);
    if (best > -INFINITY) out.height.data()[k] = best;
  }
  for (long c : landed) out.samples += c;
  return out;
}

GtDisparity gt_disparity(const ProjectedDsm& projected, const rectify::PairInputs& pair,
                         const rectify::Rectification& r, const Execution& execution) {
  GtDisparity gt;
  gt.d = ImageF(r.width, r.height, 1, NAN);
  gt.dv = ImageF(r.width, r.height, 1, NAN);
  const Homography inv = r.h_left.inverse();
  const Window& w = projected.window;
  long outside = 0, failed = 0;
  ProgressCounter progress(execution.progress_sink(), static_cast<std::size_t>(r.height),
                           "disparities");
#pragma omp parallel for num_threads(execution.resolved_threads()) schedule(dynamic) \
    reduction(+ : outside, failed)
  for (int v = 0; v < r.height; ++v) {
    for (int u = 0; u < r.width; ++u) {
      const Point2 p = inv.apply({double(u), double(v)});
      if (!(p.x >= 0 && p.y >= 0 && p.x < pair.left_size[0] && p.y < pair.left_size[1])) continue;
      const double z = bilinear_nan_clamped(projected.height, p.x - w.x, p.y - w.y);
      if (!std::isfinite(z)) continue;
      const rpc::Localization l = rpc::localize(pair.left_rpc, p, z);
      if (!l.converged) {
        ++failed;
        continue;
      }
      const Point2 q = rpc::project(pair.right_rpc, {l.lon, l.lat, z});
      const Point2 rr = r.h_right.apply(q);
      gt.d(u, v) = static_cast<float>(u - rr.x);
      gt.dv(u, v) = static_cast<float>(v - rr.y);
      outside += !(rr.x >= 0 && rr.x < r.width);
    }
    progress.advance();
  }
  gt.right_outside = outside, gt.not_converged = failed;
  return gt;
}

}  // namespace diastereo::gt
