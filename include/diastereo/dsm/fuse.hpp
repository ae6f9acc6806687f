#pragma once
// Post-processing of DSM grids: height registration and fusion of per-pair DSMs, and hole
// filling (docs/design/multi-pair-fusion.md; docs/design/s2p-behaviour.md §5.5, §6.5).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "diastereo/core/image.hpp"
#include "diastereo/core/names.hpp"

namespace diastereo::dsm {

// none: every cloud in one grid (no per-pair DSM, no registration); median: per-cell median of
// the pair DSMs; average_if_close: that median where the pairs' spread is at most
// `close_m`, else no data (s2p's fusion_operator).
enum class Fusion { None, Median, AverageIfClose };
const NameTable<Fusion>& fusion_names();  // none, median, average_if_close
inline const char* to_string(Fusion f) {
  return fusion_names().name(f).c_str();
}
// The level of the fused DSM (docs/design/multi-pair-fusion.md §2): the median of the pairs'
// levels (Consensus, the default: no pair is privileged, listing the images in another order
// does not move it, and one odd pair of three or more cannot drag it), pair 0's (First) or the
// pairs' mean (Mean: s2p adds the mean offset back).
enum class Level { Consensus, First, Mean };
const NameTable<Level>& level_names();  // consensus, first, mean
inline const char* to_string(Level l) {
  return level_names().name(l).c_str();
}

struct FusionOptions {
  Fusion method = Fusion::None;
  double close_m = 3.0;  // average_if_close: the largest max − min kept (s2p's fusion_thresh)
  // Before fusing, remove each pair's vertical offset (the pairs' levels, fitted by least
  // squares to the medians of every two pairs' per-cell differences over their common cells),
  // so that a relative pointing error of one pair shifts nothing but itself.
  bool register_heights = true;
  Level level = Level::Consensus;
  // Fewer common cells than this and a pair keeps offset 0 (reported as not registered).
  std::size_t min_common_cells = 100;
};
void check_options(const FusionOptions& options);  // Error(Usage)

struct PairOffset {
  double offset_m = 0;  // the pair's level minus pair 0's: removed from its heights
  std::size_t common_cells = 0;
  bool registered = false;  // false for pair 0 (the reference) and pairs with too few cells
};

// Pairwise agreement of two DSMs over the cells both have: |Δh| statistics. NaN without any
// common cell. Large grids are sampled on a regular lattice of at most `kAgreementSamples`.
struct Agreement {
  int a = 0, b = 0;
  std::size_t common_cells = 0;
  double median_m = 0;  // signed median of b − a
  double median_abs_m = 0, p90_abs_m = 0;
};
inline constexpr std::size_t kAgreementSamples = std::size_t{1} << 20;
Agreement agreement(const ImageF& a, const ImageF& b);

struct FusedDsm {
  ImageF dsm;
  Image<std::uint16_t> pairs;  // per cell: how many pairs have a height there
  ImageF spread;               // per cell: max − min of the registered heights (NaN below 2)
  std::vector<PairOffset> offsets;
  double offset_added_m = 0;             // the chosen level minus pair 0's, put back after fusion
  std::vector<Agreement> before, after;  // every pair of pairs, before and after registration
};

// Registers (when asked) and fuses DSMs of one grid. Error(Usage) for different sizes or
// method none (the caller rasterizes all clouds into one grid instead).
FusedDsm fuse_pairs(std::vector<ImageF> dsms, const FusionOptions& options);

// Per cell, the median of the finite values of the DSMs (the mean of the two middle ones for
// an even count); NaN where none is finite. All DSMs must have the same size (Error(Usage)).
ImageF fuse_median(const std::vector<ImageF>& dsms);

// Fills the NaN regions (4-connected) of at most `max_area` cells that do not touch the grid
// border, from their lower rim (s2p-hd's "descending Neumann" interpolation): solve the Laplace
// equation with the rim as Dirichlet data, cut the rim links along which that solution
// decreases into the hole, and solve again with the remaining links only. A hole of one cell
// (a gap between points, not an occlusion) takes the mean of its four neighbours. Bigger holes, and
// NaN regions touching the border (outside the data, not holes), stay NaN. Returns the number of
// cells filled.
std::size_t fill_small_holes(ImageF& dsm, int max_area);

}  // namespace diastereo::dsm
