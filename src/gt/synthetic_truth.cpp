#include "diastereo/gt/synthetic_truth.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::gt {

// The RPC a view was rendered with: <view>.true_rpc.json when the written one is biased.
rpc::RpcModel true_rpc(const std::filesystem::path& dir, const std::string& view) {
  const std::filesystem::path biased = dir / (view + ".true_rpc.json");
  return std::filesystem::exists(biased) ? rpc::read_rpc(biased)
                                         : rpc::read_rpc(dir / (view + ".tif"));
}

Truth exact_correspondences(const std::filesystem::path& dir, const std::string& left,
                            const std::string& right, int epsg, int step) {
  const Image<double> xl = io::read_raster_as<double>(dir / (left + ".xyz.tif"));
  const Image<double> xr = io::read_raster_as<double>(dir / (right + ".xyz.tif"));
  const rpc::RpcModel right_rpc = true_rpc(dir, right);
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(epsg), "EPSG:4326");
  Truth t;
  for (int y = 0; y < xl.height(); y += step)
    for (int x = 0; x < xl.width(); x += step) {
      double e = xl(x, y, 0), n = xl(x, y, 1);
      const double h = xl(x, y, 2);
      if (!std::isfinite(e)) continue;
      const double e0 = e, n0 = n;
      to_lonlat.forward(e, n);
      const Point2 r = rpc::project(right_rpc, {e, n, h});
      const int c = static_cast<int>(std::lround(r.x)), w = static_cast<int>(std::lround(r.y));
      if (c < 0 || w < 0 || c >= xr.width() || w >= xr.height()) continue;
      if (std::hypot(xr(c, w, 0) - e0, xr(c, w, 1) - n0, xr(c, w, 2) - h) > 0.3) {
        t.occluded.push_back({double(x), double(y)});
        continue;
      }
      t.pairs.push_back({{double(x), double(y)}, r, 1.0});
      t.heights.push_back(h);
    }
  return t;
}

DisparityTruth disparity_truth(const std::filesystem::path& dir, const std::string& left,
                               const std::string& right, int epsg, const rectify::Rectification& r,
                               int step) {
  const Truth exact = exact_correspondences(dir, left, right, epsg, step);
  DisparityTruth t;
  for (const Point2& p : exact.occluded) t.occluded.push_back(r.h_left.apply(p));
  for (const match::Match& m : exact.pairs) {
    const Point2 a = r.h_left.apply(m.left);
    t.visible.push_back({a.x, a.y, a.x - r.h_right.apply(m.right).x});
  }
  return t;
}

// The map bilinearly interpolated at (u, v); NaN unless the four pixels around are finite.
double sample_bilinear(const ImageF& map, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= map.width() || y0 + 1 >= map.height()) return NAN;
  const double fx = u - x0, fy = v - y0;
  const double a = map(x0, y0), b = map(x0 + 1, y0), c = map(x0, y0 + 1), d = map(x0 + 1, y0 + 1);
  return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
}

// Accuracy on the visible truth, `margin` px inside the rectified image.
Accuracy accuracy(const ImageF& disparity, const std::vector<TruthSample>& truth, int margin) {
  Accuracy a;
  std::vector<double> errors, inliers;
  for (const TruthSample& s : truth) {
    if (s.u < margin || s.v < margin || s.u > disparity.width() - 1 - margin ||
        s.v > disparity.height() - 1 - margin)
      continue;
    ++a.samples;
    const double d = sample_bilinear(disparity, s.u, s.v);
    if (!std::isfinite(d)) continue;
    ++a.valid;
    const double e = std::abs(d - s.d);
    a.bad1 += e > 1;
    a.mean_abs += e;
    errors.push_back(e);
    if (e <= 1) a.inlier_mean_abs += e, inliers.push_back(d - s.d);
  }
  if (a.valid) {
    a.mean_abs /= a.valid;
    if (a.valid > a.bad1) a.inlier_mean_abs /= double(a.valid - a.bad1);
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    a.median_abs = errors[errors.size() / 2];
  }
  if (!inliers.empty()) {
    std::vector<double> sorted = inliers;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    a.inlier_bias = sorted[sorted.size() / 2];
    for (double e : inliers) a.inlier_spread += std::abs(e - a.inlier_bias);
    a.inlier_spread /= double(inliers.size());
  }
  return a;
}

// Share of occluded positions whose nearest disparity pixel is NaN.
double occluded_nan_fraction(const ImageF& disparity, const std::vector<Point2>& occluded,
                             int margin) {
  std::size_t n = 0, nan = 0;
  for (const Point2& p : occluded) {
    const long x = std::lround(p.x), y = std::lround(p.y);
    if (x < margin || y < margin || x >= disparity.width() - margin ||
        y >= disparity.height() - margin)
      continue;
    ++n;
    nan += !std::isfinite(disparity(static_cast<int>(x), static_cast<int>(y)));
  }
  return n ? double(nan) / n : 0;
}

}  // namespace diastereo::gt
