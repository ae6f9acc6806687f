#pragma once
// Band-restricted exact nearest neighbours (internal to src/match; descriptor_match.hpp's
// DescriptorMatchOptions::row_band_px).

#include <opencv2/core.hpp>
#include <vector>

#include "diastereo/match/features.hpp"

namespace diastereo::match::detail {

using Neighbours = std::vector<std::vector<cv::DMatch>>;

// For every query keypoint, its k nearest train keypoints (L2 for float descriptors, Hamming for
// binary ones) among those whose row is within ±band_px of its own, nearest first.
Neighbours nearest_in_band(const Features& query, const Features& train, double band_px, int k);

}  // namespace diastereo::match::detail
