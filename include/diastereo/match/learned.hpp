#pragma once
// The learned matcher (DISK keypoints + LightGlue) behind the match library's interface: the
// network runner is its own LibTorch library (match/net); this turns its output into
// candidate matches in full-image coordinates, to be filtered like SIFT's.

#include <array>
#include <string>
#include <vector>

#include "diastereo/match/matcher.hpp"

namespace diastereo::match {

// True when this build has LibTorch (DIASTEREO_WITH_TORCH).
bool learned_matching_available();

// Candidate matches (before the RPC band and F-RANSAC) with stats.keypoints_* filled in.
// Error(Usage) without a model or in a build without LibTorch, Error(Input) for a missing or
// unsuitable model, Error(Resource) when the device is not there.
// With `features`, also the keypoints of both images (left, right). match_pair calls it for
// FeatureMethod::DiskLightGlue; other callers go through match_pair.
MatchResult learned_candidates(const MatchImage& left, const MatchImage& right,
                               const LearnedOptions& options,
                               std::array<LearnedFeatures, 2>* features = nullptr);

}  // namespace diastereo::match
