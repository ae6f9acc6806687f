#pragma once
// Relative RPC correction of several images (docs/design/bundle-adjustment.md): tie points
// between every pair of images, linked into multi-image tracks, and one image-space shift per
// image solved by robust least squares with the reference image held fixed. The corrected
// models are the input RPCs with the shift added to their row and column offsets.

#include <array>
#include <cstddef>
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
};

struct ImageShift {
  double dx_px = 0, dy_px = 0;
  std::size_t observations = 0;  // inlier observations of this image
  double rms_before_px = 0, rms_after_px = 0;
};

struct Solution {
  std::vector<ImageShift> shifts;  // one per image; the reference's is zero
  std::size_t tracks = 0, inlier_tracks = 0;
  std::size_t multi_image_tracks = 0;  // inlier tracks seen by three images or more
  double rms_before_px = 0, rms_after_px = 0;
};

// Solves for one shift per image; `rpcs[reference]` is held fixed. The gauge that tie points
// cannot see (a common height shift of every ground point, which moves every other image along
// its parallax with the reference) is fixed by keeping the heights of the pair (reference,
// first other image): that image's shift has no component along its parallax direction.
// `altitude` is the height where tracks start (the middle of the scene's range).
Solution solve_shifts(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Track>& tracks,
                      int reference, double altitude, const SolveOptions& options = {});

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
