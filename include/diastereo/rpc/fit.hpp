#pragma once
// Fitting an RPC00B model to an exact camera function by least squares (the "terrain-
// independent" RFM fit of Tao & Hu 2001): the camera is sampled on a 3-D grid over a ground
// volume, and each image coordinate's numerator and denominator are solved as a linear problem.
// Used by the synthetic-scene generator (exact pushbroom camera → RPC) and to replace rigorous
// sensor models by RPCs.

#include <functional>

#include "diastereo/core/geometry.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::rpc {

// The ground the RPC must be valid over: degrees of WGS84 lon/lat, metres above the ellipsoid.
struct GroundVolume {
  double lon_min = 0, lon_max = 0, lat_min = 0, lat_max = 0, h_min = 0, h_max = 0;
};

struct FitOptions {
  // Fit grid: nodes per axis, corners included, so the normalised volume [-1, 1]³ is sampled
  // to its faces. At least 4 per axis (a cubic along one axis needs 4 distinct values).
  int grid_xy = 20;
  int grid_h = 8;
  // Check grid: cell centres of a grid with this many cells per axis. With the defaults
  // (17 vs 20 and 7 vs 8) no check point lies on a fit node, so the residual is independent.
  int check_grid_xy = 17;
  int check_grid_h = 7;
  // Tikhonov weight λ on the non-constant coefficients: the fit minimises
  // mean(weighted residual²) + λ·Σ c², all in normalised units. 0 = none.
  double regularization = 0;
  // Number of linear solves per coordinate: the first is unweighted, each later one weights
  // the equations by 1/D of the previous solution, so the minimised error becomes the image
  // error N/D − x rather than the algebraic error x·D − N. At least 1.
  int iterations = 5;
  // Also fit the image → ground coefficients (RpcModel::inverse) on the same grid.
  bool fit_inverse = false;
};

struct FitResiduals {
  double max_px = 0;  // largest |camera − RPC| (pixels; metres for inverse_check_m)
  double rms_px = 0;
  int points = 0;
};

struct FitResult {
  RpcModel model;
  FitResiduals fit;    // on the fit grid
  FitResiduals check;  // on the independent check grid
  // If fit_inverse: ground distance in metres, on the check grid, between each check point and
  // the inverse coefficients' localization of its exact image point at its height.
  FitResiduals inverse_check_m;
};

// Exact ground → image (x = col, y = row), in our pixel-centre convention (docs/architecture.md
// §3). fit_rpc calls it sequentially, in a fixed order, from the calling thread.
using CameraFunction = std::function<Point2(const GeoPoint&)>;

// Offsets are the centre of the volume and of the image extent the fit grid reaches; scales
// are half ranges, so the volume and the projected fit grid normalise into [-1, 1].
//
// Throws Error(Usage) for an empty, inverted or non-finite volume — including h_min == h_max:
// one height says nothing about how the image moves with height, and every H term would be
// undetermined, so the caller must give the scene's height range — and for grids too small or
// options out of range. Throws Error(Input) naming the ground point when the camera returns a
// non-finite image point, or when it maps the volume onto a single row or column. Throws
// Error(Runtime) if a fitted denominator is not positive at some fit or check point, i.e. the
// model has a pole inside the volume (a camera no cubic ratio can follow; regularization may
// help). Rank deficiency (a nearly affine camera) is handled inside, by a truncated SVD.
FitResult fit_rpc(const CameraFunction& camera, const GroundVolume& volume,
                  const FitOptions& options = {});

}  // namespace diastereo::rpc
