#pragma once
// Disparity → heights and 3D points, in the rectified-left grid (docs/design/s2p-behaviour.md §5.1,
// docs/design/evaluation.md §5.2). A rectified left pixel (u, v) with disparity d
// (docs/architecture.md §3) gives p = H_left⁻¹(u, v) and q = H_right⁻¹(u − d, v); solve_height
// finds the height along the left line of sight, and the point is kept when its epipolar error is
// small enough.

#include <cstdint>
#include <optional>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/geometry.hpp"
#include "diastereo/core/homography.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/rpc/height_solver.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::triangulate {

struct PairGeometry {
  rpc::RpcModel left_rpc, right_rpc;
  Homography h_left, h_right;  // full source image → rectified: where the rays are cast
};

struct TriangulationOptions {
  rpc::HeightSolverOptions solver;
  // Points farther than this from the epipolar curve (right-image pixels) are dropped; s2p
  // computes the distance and never uses it. Infinity keeps every point.
  double max_epipolar_error_px = 1.0;
  // Pixels dropped at every border of the disparity (the paper: 32, its "neural semantic
  // aperture" margin). The output keeps the rectified grid, with NaN there: the same points as
  // the paper's crop with T(−N, −N)·H, aligned pixel for pixel with disp.tif.
  int border_trim = 0;
  // Keep only points whose left source pixel, rounded, lies in this box, edges included (s2p's
  // tile test, docs/design/s2p-behaviour.md §5.1 step 1): adjacent tiles then overlap by one pixel.
  std::optional<Box> left_roi;
  // Output CRS for the planimetric coordinates, an EPSG code (UTM of the scene by default).
  int epsg = 0;
  // Interpolate exact epipolar curves computed on a 16-px lattice (fast, the default; agrees
  // with the exact solver to ~1e-4 m, tested) or solve every pixel through the RPCs.
  bool exact = false;
};

struct TriangulationCounts {
  std::int64_t pixels = 0;             // of the disparity grid
  std::int64_t with_disparity = 0;     // finite disparity
  std::int64_t trimmed = 0;            // finite but in the border trim
  std::int64_t outside_roi = 0;        // finite but outside left_roi
  std::int64_t not_converged = 0;      // the height iteration failed
  std::int64_t epipolar_rejected = 0;  // error above max_epipolar_error_px
  std::int64_t outside_crs = 0;        // PROJ could not transform the point
  std::int64_t points = 0;             // kept
  std::int64_t exact_fallbacks =
      0;  // solved exactly (all of them with TriangulationOptions::exact)
};

// Per rectified pixel; NaN where no point was kept.
struct RectifiedPoints {
  ImageF height;          // metres above the ellipsoid
  ImageF epipolar_error;  // px; also where the point was rejected for it
  Image<double> x, y;     // in the output CRS (e.g. UTM easting, northing)
  TriangulationCounts counts;
  int epsg = 0;
  double lattice_seconds = 0;  // the height-range sample and the lattice of exact curves
  double solve_seconds = 0;    // the per-pixel loop
};

// `disparity` is the rectified-left disparity map (NaN = none).
RectifiedPoints triangulate_disparity(const ImageF& disparity, const PairGeometry& geometry,
                                      const TriangulationOptions& options,
                                      const Execution& execution = {});

// The UTM zone of the left image centre of `roi` at the left RPC's altitude offset.
int default_epsg(const rpc::RpcModel& left_rpc, const Box& roi);

}  // namespace diastereo::triangulate
