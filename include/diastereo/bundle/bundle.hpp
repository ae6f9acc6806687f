#pragma once
// Relative RPC correction of several images (docs/design/bundle-adjustment.md): tie points
// between every pair of images, linked into multi-image tracks, and one image-space shift per
// image solved by robust least squares, no image held fixed (the gauge: bundle.hpp). The corrected
// models are the input RPCs with the shift added to their row and column offsets.

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::bundle {

// One observation of a track: image `image` sees the track's ground point at `pixel`
// (full-image coordinates, integers at pixel centres).
struct Observation {
  int image = 0;
  Point2 pixel;
};
using Track = std::vector<Observation>;  // at most one observation per image

struct SolveOptions {
  int iterations = 10;  // Gauss-Newton steps per round
  int rounds = 3;       // solve, drop outlier tracks, solve again
  // A track is an outlier when one of its residuals exceeds max(min_outlier_px, 4 σ), σ the
  // robust (MAD) residual scale of the round.
  double min_outlier_px = 0.5;
  std::size_t min_tracks = 20;  // fewer inliers than this: Error(Input), nothing is corrected
  // The gauge's ε (px): the correction's size is Σ sqrt(|t_k|² + ε²), strictly convex, so that
  // the choice is unique even where two images could share a shift either way.
  double gauge_epsilon_px = 0.01;
};

struct ImageShift {
  double dx_px = 0, dy_px = 0;
  std::size_t observations = 0;  // inlier observations of this image
  double rms_before_px = 0, rms_after_px = 0;
};

// The tie points' heights against a reference DEM (docs/design/absolute-heights.md §2).
struct DemAnchor {
  std::size_t tracks = 0;  // inlier tracks with a DEM height under them
  double before_m = 0;     // median of (height − DEM) with the input RPCs
  double after_m = 0;      // the same after the correction (≈ 0 when anchored)
  double mad_m = 0;        // 1.4826 · MAD of (height − DEM) after
};

struct Solution {
  std::vector<ImageShift> shifts;  // one per image
  std::size_t tracks = 0, inlier_tracks = 0;
  std::size_t multi_image_tracks = 0;  // inlier tracks seen by three images or more
  double rms_before_px = 0, rms_after_px = 0;
  std::optional<DemAnchor> dem;  // with a reference DEM
};

// A reference DEM's ellipsoidal height at (lon, lat), nullopt where it has none.
using GroundHeight = std::function<std::optional<double>(double lon, double lat)>;

// Solves for one shift per image. Tie points see the shifts only up to a common translation of
// the ground (3 unknowns: east, north, up; every image then moves by its own projection of
// it), so the solution is chosen in that family (docs/design/bundle-adjustment.md §2, "The
// gauge"): with `dem`, the up component makes the tie points' median height agree with the
// DEM; the rest is the correction of least total size Σ_k sqrt(|t_k|² + ε²), which no image
// order changes and in which one odd image of several moves while the others stay. `altitude`
// is the height where tracks start (the middle of the scene's range).
Solution solve_shifts(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Track>& tracks,
                      double altitude, const SolveOptions& options = {},
                      const GroundHeight& dem = {});

// The model with `shift` added to its image coordinates (x' = x + dx, y' = y + dy), carrying
// the correction for rpc-info and the sidecars.
rpc::RpcModel corrected(const rpc::RpcModel& model, double dx_px, double dy_px,
                        const std::string& reference);

// Links pairwise matches into tracks: `matches[k]` pairs keypoint indices of images
// `pairs[k][0]` and `pairs[k][1]`; `points[i][j]` is keypoint j of image i. Tracks that would
// hold two keypoints of one image are dropped (an inconsistent chain of matches). Deterministic.
std::vector<Track> link_tracks(const std::vector<std::vector<Point2>>& points,
                               const std::vector<std::array<int, 2>>& pairs,
                               const std::vector<std::vector<std::array<int, 2>>>& matches);

}  // namespace diastereo::bundle
