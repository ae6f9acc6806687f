#pragma once
// The classical dense matcher of sgm-match: census cost, SGM or MGM aggregation, selection and
// post-processing, on a rectified pair held in memory. Its memory is computed from the image
// size and the disparity windows before anything is allocated (docs/architecture.md §6).

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/stereo/aggregation.hpp"
#include "diastereo/stereo/census.hpp"
#include "diastereo/stereo/cost_volume.hpp"
#include "diastereo/stereo/selection.hpp"

namespace diastereo::stereo {

struct SgmOptions {
  CensusWindow census;
  int paths = 8;
  bool mgm = false;
  int mgm_neighbours = 3;  // with mgm: s2p's TSGM for its 'mgm' recipe
  // Penalties on the 5×5 census scale (24 bits), s2p's and MGM's defaults; they are multiplied
  // by bits / 24 for other windows so that the balance between data and smoothness stays.
  double p1 = 8, p2 = 32;
  Subpixel subpixel = Subpixel::VFit;
  // Fit the sub-pixel offset on the aggregated S (default: s2p, OpenCV, libSGM) or on the
  // census costs around the pixel. S next to its minimum is shaped by the P1 penalties, which
  // locks the estimate towards whole pixels on exact pairs (a true 0.25 px fraction comes out
  // as 0.10 from S, 0.23 from the costs), but on rendered scenes, whose own precision limit is
  // ~0.25 px, S gives the better DSM (bench/accuracy_sweep.sh: MAE 0.650 vs 0.683 m on hard and
  // synchronic). docs/sgm-match.md has the numbers.
  bool subpixel_from_costs = false;
  // The filters below were chosen by bench/accuracy_sweep.sh (docs/design/dense-accuracy.md):
  // together they remove most wrong matches at occlusions and on weak texture, which dominate
  // the DSM's MAE, for ~1 point of completeness.
  double uniqueness = 0.95;  // keep a pixel when best < 0.95 × the best 2+ px away; 1: off
  bool left_right = true;
  double left_right_tau = 0.75;
  bool median = true;
  int speckle_size = 200;  // 0: off
  double speckle_range = 0.5;
  // Foreground rims (reject_foreground_rims): a pixel more than rim_jump px above the nearest
  // valid pixel within rim_reach + 1 px in a row or column is dropped. 0: off.
  double rim_jump = 3;
  int rim_reach = 100;
  // Choose on S − (paths − 1)·C (s2p's TSGM_FIX_OVERCOUNT) or on S. Default: with MGM only —
  // s2p's setting; plain SGM keeps the standard S (measured better on the synthetic presets:
  // docs/sgm-match.md).
  std::optional<bool> overcount_fix;
  std::int64_t memory_limit_mb = 4096;
  // Compute the confidence raster (SgmResult::confidence). It needs every pass's own argmin at
  // every pixel, a search over the slots that is 15–18 % of the aggregation's time and 2 bytes
  // per pixel and pass; the pipeline, which reads no confidence, turns it off.
  bool confidence = true;
};

// Error(Usage) for any option out of range: the checks of stereo/options.hpp's table.
void check_options(const SgmOptions& options);

// Where the sub-pixel fit is made: "costs" (true) or "aggregate" (false).
const NameTable<bool>& subpixel_source_names();

// The overcount fix the options resolve to.
bool uses_overcount_fix(const SgmOptions& options);

// P1 and P2 in cost units for the options' census window.
AggregationOptions aggregation_options(const SgmOptions& options);

struct MemoryEstimate {
  std::uint64_t cost_volume = 0;  // 1 byte per pixel and slot
  std::uint64_t aggregate = 0;    // 1 or 2 bytes per pixel and slot (waiting_sum_bytes)
  std::uint64_t pass_minima = 0;  // 2 bytes per pixel and pass, with the confidence
  std::uint64_t line_buffers = 0;
  std::uint64_t images = 0;  // inputs, census codes, windows, output maps
  std::uint64_t total() const {
    return cost_volume + aggregate + pass_minima + line_buffers + images;
  }
};

MemoryEstimate estimate_memory(int width, int height, int span, const SgmOptions& options,
                               int threads);

// Error(Resource) when the estimate is above options.memory_limit_mb, saying how much is needed
// and how to get under the limit (smaller tiles, a narrower range).
void check_memory(const MemoryEstimate& estimate, const SgmOptions& options, int width, int height,
                  int span);

struct SgmStats {
  std::size_t pixels = 0, left_valid = 0, valid = 0;
  std::size_t not_unique = 0, median_lost = 0, left_right_rejected = 0, speckles_removed = 0,
              unmatched_rejected = 0, rims_removed = 0;
  std::map<std::string, double> seconds;  // per stage
};

struct SgmResult {
  ImageF disparity;    // our sign, NaN invalid
  ImageU8 confidence;  // agreeing passes (0 … paths), 255 where the disparity is NaN; empty
                       // without SgmOptions::confidence
  SgmStats stats;
};

// Matches rectified `left` against `right` (same size, NaN = no data) in `windows`. Checks the
// memory budget first. Error(Input) when the sizes differ.
SgmResult match_sgm(const ImageF& left, const ImageF& right, const DisparityWindows& windows,
                    const SgmOptions& options, const Execution& execution = {});

}  // namespace diastereo::stereo
