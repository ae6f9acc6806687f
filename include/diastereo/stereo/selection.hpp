#pragma once
// From the aggregated volume to disparity maps: winner-take-all, the uniqueness test,
// sub-pixel refinement and the consensus confidence, for the left view and — from the same
// volume, as libSGM and OpenCV do — for the right view, which the left-right check needs.

#include <cstdint>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/core/names.hpp"
#include "diastereo/stereo/aggregation.hpp"
#include "diastereo/stereo/cost_volume.hpp"

namespace diastereo::stereo {

enum class Subpixel {
  None,      // integer winner-take-all
  VFit,      // symmetric "V" through S(d − 1), S(d), S(d + 1) (s2p's vfit)
  Parabola,  // parabola through the same three values (libSGM, OpenCV)
};
const NameTable<Subpixel>& subpixel_names();  // none, vfit, parabola
inline const std::string& to_string(Subpixel mode) {
  return subpixel_names().name(mode);
}

// The offset in [−0.5, 0.5] of the minimum from the middle sample, given the costs at d − 1,
// d and d + 1 with `centre` the lowest. 0 when the three are flat.
double subpixel_offset(Subpixel mode, double before, double centre, double after);

struct SelectionOptions {
  Subpixel subpixel = Subpixel::VFit;
  // Keep a pixel when its best cost is below `uniqueness` × the best cost at least two slots
  // away; 1 turns the test off.
  double uniqueness = 1.0;
  // Where the sub-pixel fit reads its samples: the census costs summed over the 3×3 pixels
  // around, re-centred on their lowest of d − 1, d, d + 1 and kept within 0.5 px of S's choice;
  // or the aggregated S (s2p, OpenCV, libSGM), whose shape next to its minimum comes from the
  // P1 penalties and locks the fit towards whole pixels.
  bool subpixel_on_costs = true;
  // Subtract (passes − 1) · C from S before choosing: C is counted once per pass otherwise
  // (Drory et al. 2014; s2p's TSGM_FIX_OVERCOUNT).
  bool overcount_fix = true;
  // Count the passes that agree with each choice (Selection::confidence); needs the passes'
  // argmins (AggregationOptions::pass_argmins). false leaves the confidence empty.
  bool confidence = true;
};

struct Selection {
  ImageF left, right;  // disparities (our sign), NaN where no data or rejected
  // With the fit on the costs: the left map refined on S like the right one, which the
  // left-right check compares (both views refined alike); empty otherwise.
  ImageF left_for_check;
  ImageU8 confidence;          // passes whose own minimum is the chosen slot; 255 = no data; empty
                               // without SelectionOptions::confidence
  std::size_t not_unique = 0;  // left pixels the uniqueness test rejected
};

// Chooses the disparities row by row from the rows of S that aggregate_costs_by_row hands
// over, in any order and from several threads at once (each writes only its row of the maps).
class RowSelection {
 public:
  // `threads`: the most workers that will call select_row at once (AggregatedRow::thread).
  RowSelection(const CostVolume& costs, const DisparityWindows& windows, const ImageU8& left_valid,
               const ImageU8& right_valid, const SelectionOptions& options, int threads);
  RowSelection(const RowSelection&) = delete;
  RowSelection& operator=(const RowSelection&) = delete;
  ~RowSelection();

  void select_row(const AggregatedRow& row);
  // The maps, once every row has been selected.
  Selection take();

 private:
  struct Scratch;
  const CostVolume& costs_;
  const DisparityWindows& windows_;
  const ImageU8& left_valid_;
  const ImageU8& right_valid_;
  const SelectionOptions options_;
  Selection out_;
  std::vector<Scratch> scratch_;  // per worker
};

}  // namespace diastereo::stereo
