#pragma once
// Sub-pixel refinement of a tie point by zero-mean normalised cross-correlation, the right
// window warped by the local affine map between the images (docs/design/bundle-adjustment.md
// §1): SIFT puts a keypoint within a few tenths of a pixel, and those tenths are what the
// shifts are made of.

#include <optional>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"

namespace diastereo::bundle {

struct Chip {
  ImageF pixels;  // one band
  Point2 origin;  // full-image position of pixels(0, 0)
};

// d(right)/d(left) near the tie points: [a b; c d] maps a left offset to a right one.
struct LocalAffine {
  double a = 1, b = 0, c = 0, d = 1;
};

struct RefineOptions {
  int half_window = 5;     // (2·5+1)² samples (7 and 10 measured worse)
  double search_px = 1.5;  // the right point moves at most this far
  double min_ncc = 0.6;    // below: the tie point is dropped
};

// The refined right point, or nothing when the windows leave the chips, the texture is flat or
// the best correlation is below min_ncc.
std::optional<Point2> refine_tie_point(const Chip& left, const Point2& p_left, const Chip& right,
                                       const Point2& p_right, const LocalAffine& affine,
                                       const RefineOptions& options = {});

}  // namespace diastereo::bundle
