#pragma once
// Exact disparity of a synthetic pair after rectification, for the accuracy tests of sgm-match
// and the stereo benchmark. Each left pixel's true 3D point (synth-scene's xyz raster) is
// projected into the right view with its true RPC; where the right view sees the same point
// (its own xyz agrees within 0.3 m) the pair goes through rect.json's homographies:
// u = H_left(p).x, d = u − H_right(q).x. Where the right view sees another, nearer point the
// left pixel is occluded.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "diastereo/core/homography.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rpc/model.hpp"
#include "support/synthetic_truth.hpp"

namespace diastereo::stereo::test {

struct TruthSample {
  double u, v, d;  // rectified left position (not a pixel centre in general) and disparity
};

struct DisparityTruth {
  std::vector<TruthSample> visible;
  std::vector<Point2> occluded;  // rectified left positions the right view does not see
};

inline DisparityTruth disparity_truth(const std::filesystem::path& dir, const std::string& left,
                                      const std::string& right, int epsg,
                                      const rectify::Rectification& r, int step = 1) {
  const diastereo::test::Truth exact =
      diastereo::test::exact_correspondences(dir, left, right, epsg, step);
  DisparityTruth t;
  for (const Point2& p : exact.occluded) t.occluded.push_back(r.h_left.apply(p));
  for (const match::Match& m : exact.pairs) {
    const Point2 a = r.h_left.apply(m.left);
    t.visible.push_back({a.x, a.y, a.x - r.h_right.apply(m.right).x});
  }
  return t;
}

// The map bilinearly interpolated at (u, v); NaN unless the four pixels around are finite.
inline double sample_bilinear(const ImageF& map, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= map.width() || y0 + 1 >= map.height()) return NAN;
  const double fx = u - x0, fy = v - y0;
  const double a = map(x0, y0), b = map(x0 + 1, y0), c = map(x0, y0 + 1), d = map(x0 + 1, y0 + 1);
  return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
}

struct Accuracy {
  std::size_t samples = 0, valid = 0, bad1 = 0;
  double mean_abs = 0;         // over the valid samples
  double median_abs = 0;       // over the valid samples
  double inlier_mean_abs = 0;  // over the valid samples within 1 px
  // Within 1 px, the signed median error, and the mean distance to it: the sub-pixel precision
  // without the constant offset the synthetic scenes give every matcher (about +0.1 px on the
  // ground, for OpenCV's SGBM as for ours).
  double inlier_bias = 0, inlier_spread = 0;
  double valid_fraction() const { return samples ? double(valid) / samples : 0; }
  double bad1_rate() const { return valid ? double(bad1) / valid : 1; }  // among valid ones
  // Bad or missing: a matcher cannot look good by rejecting everything hard.
  double bad1_or_missing() const { return samples ? double(bad1 + samples - valid) / samples : 1; }
};

// Accuracy on the visible truth, `margin` px inside the rectified image.
inline Accuracy accuracy(const ImageF& disparity, const std::vector<TruthSample>& truth,
                         int margin = 8) {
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
inline double occluded_nan_fraction(const ImageF& disparity, const std::vector<Point2>& occluded,
                                    int margin = 8) {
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

}  // namespace diastereo::stereo::test
