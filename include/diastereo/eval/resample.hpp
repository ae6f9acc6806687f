#pragma once
// Bringing a predicted DSM onto the GT grid (docs/design/evaluation.md §6.2 step 1, misc.crop_dsm):
// the identity when the grids agree (the paper's case: the DSM was rasterised on the GT grid);
// nearest neighbour at each GT cell centre when only the extent or resolution differs (what
// gdal_translate -projwin -tr does by default); bilinear when the CRS differs (the paper's
// gdalwarp), NaN wherever a contributing cell is NaN.

#include <string>

#include "diastereo/core/image.hpp"
#include "diastereo/eval/grid.hpp"

namespace diastereo::eval {

struct Resampled {
  ImageF values;           // on the target grid, NaN outside the source
  std::string method;      // "identity", "nearest" or "bilinear"
  long overlap_cells = 0;  // target cells whose centre falls inside the source raster
};

Resampled resample_to_grid(const ImageF& source, const Grid& source_grid, const Grid& target);

}  // namespace diastereo::eval
