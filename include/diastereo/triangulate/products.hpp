#pragma once
// What triangulate derives from the rectified points: the coloured point cloud, and the heights
// resampled onto the left image's own pixel grid.

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/homography.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/io/ply.hpp"
#include "diastereo/triangulate/heights.hpp"

namespace diastereo::triangulate {

// Every kept point, row by row, with the colour of its rectified left pixel (1–99 % stretch to
// 8 bits, a grey image in all three channels; docs/design/s2p-behaviour.md §5.4) when `colours` is
// not empty, and its epipolar error as the float column "epipolar_error".
io::PlyCloud make_cloud(const RectifiedPoints& points, const ImageF& colours);

// The same points written to a LAS 1.4 file as they are found, a block of rows at a time (no
// copy of the whole cloud): the PLY's colours ×257 as 16-bit RGB, the rectified left pixel's own
// grey value (the mean of its bands, clamped to 0..65535) as intensity, and the extra
// dimensions "epipolar_error" (float32, px, as the PLY's column) and "pair_index" (uint16, also
// the point source ID). Returns the number of points written.
std::uint64_t write_las_cloud(const std::filesystem::path& path, const RectifiedPoints& points,
                              const ImageF& colours, int pair_index);

// Heights on the left image grid over `box` (integer corner, size rounded up):
// out(i, j) = height(H_left·(x0 + i, y0 + j)), bilinear, NaN unless all four rectified pixels
// around have a height (no interpolation across holes or occlusion edges).
ImageF heights_on_left_grid(const ImageF& rectified_height, const Homography& h_left,
                            const Box& box);

}  // namespace diastereo::triangulate
