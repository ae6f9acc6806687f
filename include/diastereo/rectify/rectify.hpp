#pragma once
// Epipolar rectification of an RPC image pair, made safe for multi-date pairs
// (docs/design/rectification.md §9.3, the paper's Algorithm 1 with the released code's defaults):
// virtual RPC matches → affine F (sign fixed) → rectifying similarities → shear at z_avg → polarity
// (disparity grows with altitude, else both images mirrored) → preliminary warp → sparse matches →
// robust translation t (low quantile of uL − uR minus a margin) and vertical correction s =
// median(vL − vR) after a vertical-residual gate → final homographies. Warping is in warp.hpp.
//
// Disparity convention (docs/architecture.md §3): rectified left (u, v) with disparity d matches
// rectified right (u − d, v); d > 0 and grows with altitude.

#include <functional>
#include <optional>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/homography.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/match/epipolar.hpp"
#include "diastereo/match/types.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::rectify {

struct RectifyOptions {
  std::optional<Box>
      roi;  // in left-image pixels; default: the part of the left image the right one sees
  double roi_margin_px = 0;  // grows the ROI on every side
  std::optional<double> h_min,
      h_max;                     // altitude range; default the left RPC's alt_offset ± alt_scale
  int virtual_grid = 10;         // virtual matches per axis (10³ as the paper's code)
  double polarity_probe_m = 50;  // height step of the polarity test
  double margin_px = 50;         // minimum disparity after the translation (paper code: 50)
  double quantile = 0.005;       // of uL − uR for t (0 reproduces the paper's min)
  double vertical_gate_px = 2;   // matches with |vL − vR − median| above this are dropped
  int min_matches = 20;          // fewer good matches: altitude-range fallback
  double range_margin = 0.2;     // disparity range widened by this share of its width (≥ 10 px)
  // Widen the canvas to the left by d_max columns, so that every ROI pixel's right match
  // (u − d) lies inside it; without it the first d_max columns cannot be matched, which a tiled
  // run would see as a strip lost at every tile.
  bool extend_left = false;
};

// Statistics of vertical residuals vL − vR of the sparse matches, in rectified pixels.
struct ResidualStats {
  int count = 0;
  double median = 0, mad = 0, min = 0, max = 0, p99_abs = 0;
};

struct Rectification {
  Homography h_left, h_right;   // full source image → rectified canvas
  int width = 0, height = 0;    // canvas
  bool flipped = false;         // both images mirrored so that disparity grows with altitude
  double d_min = 0, d_max = 0;  // disparity range of the rectified pair
  double h_min = 0, h_max = 0;  // altitude range used
  Box roi;                      // in the left image
  double translation_t = 0, vertical_s = 0;
  std::string fallback;  // empty, or why the altitude-range fallback ran
  // Where the altitude range came from: "tile matches" (the survey's matches in and around the
  // tile), "pair range" (a retry), "given" or "rpc" (too few matches), or "matches" (this
  // tile's own preliminary matching, rectify_pair); and how many matches and how far around.
  std::string range_source;
  int range_matches = 0;
  double range_context_px = 0;
  int matches_found = 0, matches_used = 0;
  ResidualStats before, after;     // vertical residuals of the used matches before/after s
  double rpc_epipolar_rms_px = 0;  // virtual matches' |vL − vR| RMS after the similarities
  match::AffineFundamental fundamental;
};

// Finds sparse matches between the preliminary rectified left and right images (NaN outside
// the source); coordinates in those images.
using RectifiedMatcher = std::function<match::Matches(const ImageF& left, const ImageF& right)>;

struct PairInputs {
  rpc::RpcModel left_rpc, right_rpc;
  std::array<int, 2> left_size{}, right_size{};  // [width, height] of the source images
  mask::ImageMask left_mask, right_mask;         // excluded source pixels (none by default)
};

// The left-image box of what the right image sees at height h (not clipped to the left image).
Box overlap_roi(const PairInputs& pair, double h);

// The geometric part alone (steps up to the polarity test): no images needed. `t` and `s` are
// still zero; the disparity range is the altitude range's.
Rectification rpc_rectification(const PairInputs& pair, const RectifyOptions& options);

// The whole algorithm; `warp_preliminary` makes the preliminary pair for the matcher (it is
// given the rectification so far and returns the two rectified images).
using PreliminaryWarp = std::function<std::pair<ImageF, ImageF>(const Rectification&)>;
Rectification rectify_pair(const PairInputs& pair, const RectifyOptions& options,
                           const PreliminaryWarp& warp_preliminary, const RectifiedMatcher& matcher,
                           const Execution& execution);

// The disparity range that the altitude range [h_min, h_max] gives over the ROI through the
// RPCs (s2p's altitude_range_to_disp_range), in the frame of `r`.
std::pair<double, double> altitude_disparity_range(const PairInputs& pair, const Rectification& r,
                                                   double h_min, double h_max);

}  // namespace diastereo::rectify
