#pragma once
// The exact ground truth of a synthetic pair (synth-scene --write-xyz): each left pixel's
// visible 3D point projected into the right view with that view's *true* RPC, kept where the
// right view sees the same point (not occluded); through a rectification, the exact disparity
// of every such pixel, and a disparity map scored against it. The tests of every stage and
// bench/stereo_bench measure against it, so that a figure in a note is computed as the test
// that guards it.

#include <filesystem>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/match/types.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::gt {

struct Truth {
  match::Matches pairs;  // full-image coordinates
  std::vector<double> heights;
  std::vector<Point2> occluded;  // left pixels whose point the right view does not see
};

// The RPC a view was rendered with: <view>.true_rpc.json when the written one is biased.
rpc::RpcModel true_rpc(const std::filesystem::path& dir, const std::string& view);

// Every `step`-th left pixel's correspondence (the scene's UTM zone `epsg`).
Truth exact_correspondences(const std::filesystem::path& dir, const std::string& left,
                            const std::string& right, int epsg, int step = 3);

struct TruthSample {
  double u, v, d;  // rectified left position (not a pixel centre in general) and disparity
};

struct DisparityTruth {
  std::vector<TruthSample> visible;
  std::vector<Point2> occluded;  // rectified left positions the right view does not see
};

DisparityTruth disparity_truth(const std::filesystem::path& dir, const std::string& left,
                               const std::string& right, int epsg, const rectify::Rectification& r,
                               int step = 1);

// The map bilinearly interpolated at (u, v); NaN unless the four pixels around are finite.
double sample_bilinear(const ImageF& map, double u, double v);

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
Accuracy accuracy(const ImageF& disparity, const std::vector<TruthSample>& truth, int margin = 8);

// Share of occluded positions whose nearest disparity pixel is NaN.
double occluded_nan_fraction(const ImageF& disparity, const std::vector<Point2>& occluded,
                             int margin = 8);

}  // namespace diastereo::gt
