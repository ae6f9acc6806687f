#pragma once
// A DSM's vertical offset to a reference DEM, compared area for area
// (docs/design/absolute-heights.md §3): a 30 m DEM of a town (Copernicus GLO-30, SRTM) holds the
// mean height of each of its cells, roofs and streets together, so the DSM is averaged over the
// same cells before the two are compared; the median over the cells is the offset. Comparing
// points with it instead (the survey's matches, which favour ground and roof edges) is biased by
// the buildings' share of each cell.

#include <cstddef>
#include <string>
#include <vector>

#include "diastereo/core/image.hpp"
#include "diastereo/dsm/grid.hpp"
#include "diastereo/io/dem.hpp"

namespace diastereo::dsm {

// Fewer DEM cells under a DSM than this give no offset: the median of a handful of 30–90 m cells
// against a DSM of a few hundred metres is the terrain's luck, not the DSM's level (the CNES
// Ventoux crops sit on 4 or 5 SRTM cells, whose medians differ by 2.7 m with the order of the
// images; 25 cells bring a 2 m DEM error down to ~0.5 m on the median).
inline constexpr std::size_t kMinAnchorCells = 25;

struct DemOffset {
  double offset_m = 0;    // median over the DEM cells of mean(DSM in the cell) − DEM
  double mad_m = 0;       // 1.4826 · MAD of those differences
  std::size_t cells = 0;  // DEM cells compared (at least half of their DSM cells with a height)
};

// The DEM read over the grid's ground (its corners in longitude/latitude, widened by 10 %).
io::ReferenceDem dem_over_grid(const io::DemSource& dem, const Grid& grid);

// Which DEM cell each cell of `grid` falls in (on a lattice of at most about 4 M grid cells),
// found once: every pair's DSM on the grid is then compared with the DEM without transforming
// a coordinate again.
class DemCells {
 public:
  DemCells(const Grid& grid, const io::ReferenceDem& dem);
  // The offset of `dsm` (on the grid) to the DEM. No DEM cell compared: cells 0, offset 0.
  DemOffset offset_of(const ImageF& dsm) const;

 private:
  struct Member {
    std::size_t cell;  // index of the grid cell in the DSM
    std::size_t bin;   // index of its DEM cell among bins_
  };
  struct Bin {
    double dem = 0;         // the DEM cell's height
    std::size_t total = 0;  // grid cells sampled in it
  };
  std::vector<Member> members_;
  std::vector<Bin> bins_;
};

}  // namespace diastereo::dsm
