#pragma once
// Geometric filters of a match list: the fundamental-matrix RANSAC of the paper's code
// (docs/design/rectification.md §5.3) and the band around the epipolar lines that the two RPCs
// predict (s2p's epipolar pre-filter), plus the image regions that the RPCs say two images share.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "diastereo/core/geometry.hpp"
#include "diastereo/match/epipolar.hpp"
#include "diastereo/match/types.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::match {

struct RansacOptions {
  double threshold_px = 0.5;  // distance to the epipolar lines, in pixels (§5.3)
  double confidence = 0.99;
  int max_iterations = 1000;  // OpenCV's default
  int seed = 1;               // for cv::setRNGSeed; OpenCV's RANSAC also seeds itself
  // Below this many matches the filter is not run and every match is kept (§5.3: "with fewer
  // than 8 matches there is no filtering").
  std::size_t min_matches = 8;
};

struct RansacReport {
  bool applied = false;
  std::string note;  // why it was skipped, or why nothing survived
};

// cv::findFundamentalMat(FM_RANSAC) inliers, in the input order. When OpenCV finds no model
// the result is empty (the reference code's behaviour) and the report says so.
Matches keep_fundamental_inliers(const Matches& matches, const RansacOptions& options,
                                 RansacReport* report = nullptr);

// Matches whose right point lies within `band_px` of the epipolar line of its left point.
Matches keep_within_epipolar_band(const Matches& matches, const AffineFundamental& f,
                                  double band_px);

// The affine epipolar geometry that the RPCs predict over `region` of the left image and the
// heights [h_min, h_max]: fit_affine_fundamental on an n × n × n grid of virtual matches.
AffineFundamental rpc_affine_fundamental(const rpc::RpcModel& left, const rpc::RpcModel& right,
                                         const Box& region, double h_min, double h_max, int n = 10);

// The pixel box [x, x + width) × [y, y + height) as a continuous Box of pixel areas, from the
// left edge of its first pixel (x − 0.5) to the right edge of its last.
Box pixel_area(const Window& window);

// The part of `left_window` (left-image pixels) that the right image's `right_window` sees at
// some height of [h_min, h_max], by the RPCs: the bounding box of the right window's corners
// localized at both heights and projected into the left image, clipped to left_window. Empty
// (width 0) when they do not overlap or a localization fails.
Window left_overlap(const rpc::RpcModel& left, const rpc::RpcModel& right,
                    const Window& left_window, const Window& right_window, double h_min,
                    double h_max);

// The right-image window that sees the left `roi` at some height of [h_min, h_max], widened by
// `margin_px` on each side and clipped to the right image of `right_size` = [width, height].
// Error(Input) when the RPCs do not map the ROI into the right image at all.
Window right_window_for(const rpc::RpcModel& left, const rpc::RpcModel& right, const Window& roi,
                        double h_min, double h_max, std::array<int, 2> right_size, int margin_px);

}  // namespace diastereo::match
