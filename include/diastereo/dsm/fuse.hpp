#pragma once
// Post-processing of DSM grids: fusion of per-pair DSMs and hole filling (S2P_REFERENCE.md
// §5.5, §6.5).

#include <cstddef>
#include <vector>

#include "diastereo/core/image.hpp"

namespace diastereo::dsm {

// Per cell, the median of the finite values of the DSMs (the mean of the two middle ones for
// an even count); NaN where none is finite. All DSMs must have the same size (Error(Usage)).
ImageF fuse_median(const std::vector<ImageF>& dsms);

// Fills the NaN regions (4-connected) of at most `max_area` cells that do not touch the grid
// border, from their lower rim (s2p-hd's "descending Neumann" interpolation): solve the Laplace
// equation with the rim as Dirichlet data, cut the rim links along which that solution
// decreases into the hole, and solve again with the remaining links only. Bigger holes, and
// NaN regions touching the border (outside the data, not holes), stay NaN. Returns the number of
// cells filled.
std::size_t fill_small_holes(ImageF& dsm, int max_area);

}  // namespace diastereo::dsm
