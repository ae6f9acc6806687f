#pragma once
// Ground-truth disparities of a rectified pair from a DSM: the paper's Algorithm 2 as
// docs/design/rectification.md §7.1–7.2 gives it.
//   ProjectDSM: the DSM upsampled ×4 (bilinear between cell centres, edge-clamped; NaN where a
//   contributing cell is NaN), every sample projected into the raw left image with the left RPC
//   at its own height, rounded to the nearest pixel, highest sample kept (z-buffer max), NaN
//   where none landed.
//   Per rectified left pixel (u, v): (x, y) = H_L⁻¹(u, v) inside the raw left image; z = the
//   projected DSM there (bilinear, NaN if any of the 4 pixels is NaN); localise with the left
//   RPC at z, project with the right RPC, (u_R, v_R) = H_R(x_R, y_R); D = u − u_R
//   (docs/architecture.md §3: left (u, v) matches right (u − D, v)) and Dv = v − v_R.

#include <nlohmann/json.hpp>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/eval/grid.hpp"
#include "diastereo/match/types.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::gt {

struct ProjectedDsm {
  ImageF height;  // heights seen at the pixels of `window` of the raw left image, NaN = none
  Window window;
  long samples = 0;  // upsampled DSM samples that landed in the window
};

// Only the DSM cells whose ground can appear in `window` (at the DSM's height range) are used.
ProjectedDsm project_dsm(const ImageF& dsm, const eval::Grid& grid, const rpc::RpcModel& left_rpc,
                         const Window& window, int upsample, const Execution& execution = {});

// The raw left window a canvas needs: bbox of H_L⁻¹(canvas) plus `margin` px, clipped.
Window left_window_for(const rectify::Rectification& r, std::array<int, 2> left_size,
                       int margin = 3);

struct GtDisparity {
  ImageF d, dv;            // canvas size, NaN invalid
  long right_outside = 0;  // valid pixels whose u_R falls outside [0, canvas width)
  long not_converged = 0;  // left RPC localisations that failed
};

GtDisparity gt_disparity(const ProjectedDsm& projected, const rectify::PairInputs& pair,
                         const rectify::Rectification& r, const Execution& execution = {});

// QA of docs/design/rectification.md §8.2 (c)–(f): valid share, range against [d_min, d_max], Dv
// statistics, right-frame coverage.
nlohmann::json gt_disparity_qa(const GtDisparity& gt, const rectify::Rectification& r);

// QA (c): sparse matches (full-image coordinates) against the GT: median and MAD of
// (u_L − u_R) − D(u_L, v_L) over the matches where D is defined.
nlohmann::json match_offset_qa(const match::Matches& matches, const GtDisparity& gt,
                               const rectify::Rectification& r);

// QA (c) with a dense disparity map of the same canvas: statistics of d_match − D.
nlohmann::json disparity_offset_qa(const ImageF& disparity, const GtDisparity& gt);

}  // namespace diastereo::gt
