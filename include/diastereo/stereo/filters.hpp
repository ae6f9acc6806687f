#pragma once
// Post-processing of disparity maps, in s2p's order (docs/design/s2p-behaviour.md §4.2 step 6):
// median, left-right check, speckle removal; then the rejection of matches into no-data (§4.3).
// Each returns how many pixels it turned into NaN, for the sidecar's statistics.

#include <cstddef>

#include "diastereo/core/image.hpp"

namespace diastereo::stereo {

// 3×3 median of the finite values around each finite pixel (the mean of the two middle ones
// when their count is even). NaN pixels stay NaN: the filter smooths, it does not fill holes.
ImageF median3x3(const ImageF& disparity, int threads = 0);  // threads 0: all

// Symmetric check (our sign): left pixel u with disparity dL looks at right pixel
// xr = round(u − dL); it is rejected when xr is outside the image, the right disparity there is
// NaN, or |xr + dR(xr) − u| > tau.
std::size_t left_right_check(ImageF& left, const ImageF& right, double tau, int threads = 1);

// Removes 4-connected regions of at most `max_size` pixels, where neighbours belong together
// when their disparities differ by at most `max_difference` px (OpenCV's speckle filter, s2p's
// remove_small_cc). max_size 0 does nothing.
std::size_t remove_speckles(ImageF& disparity, int max_size, double max_difference,
                            int threads = 1);

// Rejects pixels whose match round(u − d) is outside the right image or lands on a right
// pixel without data (`right_valid` 0): no such match can be true.
std::size_t reject_unmatched(ImageF& disparity, const ImageU8& right_valid, int threads = 1);

// Rejects the foreground rims: a pixel is dropped when, in one of the four directions, the
// nearest finite pixel at most `reach + 1` px away has a disparity more than `jump` px smaller.
// Census windows and the aggregation carry a roof's disparity over the first pixels past its
// edge (fattening), and those pixels pass the left-right check; the background side of the same
// edge is right (docs/design/dense-accuracy.md, "Foreground rims"). jump <= 0 does nothing.
std::size_t reject_foreground_rims(ImageF& disparity, double jump, int reach, int threads = 1);

}  // namespace diastereo::stereo
