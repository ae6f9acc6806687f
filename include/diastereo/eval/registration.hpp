#pragma once
// Registration of a predicted DSM to the GT (docs/design/evaluation.md §6.2, the paper's
// dsmr.compute_shift): an integer horizontal shift found by multiscale NCC — halve both rasters
// while their smaller side exceeds `min_side`, search ±`radius` cells around twice the coarser
// level's shift — then the mean vertical offset over the co-valid cells at that shift. No
// sub-pixel shift, no tilt.
//
// Convention: aligned(x, y) = pred(x + dx, y + dy) + dz, NaN where (x + dx, y + dy) is outside.

#include "diastereo/core/image.hpp"

namespace diastereo::eval {

struct RegistrationOptions {
  int radius = 5;      // cells searched on each side at each level (irange)
  int min_side = 100;  // recurse while min(width, height) > this
  // Copy the reference's downsample2x quirk (2×2 blocks starting at odd indices) for
  // bit-identical shifts; the default averages the blocks that start at (2x, 2y).
  bool paper_downsample = false;
};

struct Registration {
  int dx = 0, dy = 0;  // cells
  double dz = 0;       // metres, mean(gt) − mean(shifted pred) over co-valid cells
  double ncc = 0;      // at the chosen shift (NaN when no shift had a defined NCC)
  int levels = 1;      // pyramid levels searched
  int reach = 0;       // largest |shift| the pyramid can reach
  // The finest level's best shift sits on the edge of its window: the NCC still grew towards
  // the edge, so the true shift is likely beyond what the search covers.
  bool beyond_search_range = false;
};

// `gt` and `pred` on the same grid (NaN = no data). Shapes must agree.
Registration register_dsm(const ImageF& gt, const ImageF& pred, const RegistrationOptions& options);

// pred(x + dx, y + dy) + dz.
ImageF apply_registration(const ImageF& pred, const Registration& registration);

// Pearson correlation of gt(x, y) and pred(x + dx, y + dy) over co-valid cells; NaN when fewer
// than 2 cells or a variance is 0.
double shifted_ncc(const ImageF& gt, const ImageF& pred, int dx, int dy);

// One pyramid step: ceil(w/2) × ceil(h/2), NaN-mean of each 2×2 block (out-of-range samples
// ignored); `paper_quirk` starts the block at (min(2x+1, w−1), min(2y+1, h−1)).
ImageF downsample2x(const ImageF& image, bool paper_quirk);

}  // namespace diastereo::eval
