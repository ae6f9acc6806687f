#pragma once
// Nearest-neighbour matching of descriptors: Lowe's ratio test, the mutual check, exact
// (brute force) or approximate (FLANN) search, in a deterministic order.

#include <cstdint>

#include "diastereo/match/features.hpp"
#include "diastereo/match/types.hpp"

namespace diastereo::match {

struct DescriptorMatchOptions {
  double ratio = 0.8;  // keep d1 < ratio · d2 (Lowe); >= 1 keeps every nearest neighbour
  bool mutual = true;  // keep only pairs that are each other's nearest neighbour
  // Approximate search: KD-trees (5 trees, 50 checks) for SIFT, LSH (6 tables, 12-bit keys,
  // multi-probe 1) for AKAZE's binary descriptors. Off: exact brute force.
  bool flann = false;
  // > 0: exact search among the keypoints whose row is within ± this of the query's (a
  // rectified pair, whose matches lie on the same row up to the pointing error); FLANN unused.
  double row_band_px = 0;
  std::uint64_t seed = 42;  // FLANN builds randomized trees and hash tables
};

struct DescriptorMatchCounts {
  std::size_t after_ratio = 0;   // left keypoints whose nearest neighbour passed the ratio test
  std::size_t after_mutual = 0;  // of those, the mutual ones (= after_ratio when mutual is off)
};

// Query = left, train = right. Score = 1 − d1/d2 (1: unambiguous; 1 when the right image has a
// single keypoint). Matches come sorted (sort_matches). Error(Usage) when the two feature sets
// come from different methods. FLANN reseeds OpenCV's RNG of the calling thread.
Matches match_descriptors(const Features& left, const Features& right,
                          const DescriptorMatchOptions& options,
                          DescriptorMatchCounts* counts = nullptr);

// The canonical order of match lists: left (y, x), then right (y, x), then higher score first.
void sort_matches(Matches& matches);

}  // namespace diastereo::match
