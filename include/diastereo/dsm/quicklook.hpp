#pragma once
// A picture of a DSM for people: heights colour-mapped (2nd–98th percentile), shaded by a
// hillshade, with a scale bar under the map and a colour legend with its heights beside it.

#include <array>
#include <cstdint>
#include <filesystem>

#include "diastereo/core/image.hpp"
#include "diastereo/dsm/grid.hpp"

namespace diastereo::dsm {

// The colour of t ∈ [0, 1] (clamped) on a terrain-like map: blue-green, green, yellow, brown,
// white.
std::array<std::uint8_t, 3> height_colour(double t);

// Lambertian hillshade in [0, 1] (Horn's slope; sun at `azimuth_deg` clockwise from north,
// `altitude_deg` above the horizon); cell sizes dx, dy in the units of the heights. A NaN
// neighbour is replaced by the centre cell; NaN cells stay NaN. Flat ground gives
// sin(altitude).
ImageF hillshade(const ImageF& dsm, double dx, double dy, double azimuth_deg = 315,
                 double altitude_deg = 45);

// The whole picture, RGB. Big DSMs are reduced (NaN-aware block mean) to at most `max_size`
// pixels a side, small ones enlarged to at least 256; NaN cells are dark grey.
ImageU8 render_quicklook(const ImageF& dsm, const Grid& grid, int max_size = 2048);

// render_quicklook written as PNG (atomically).
void write_quicklook(const std::filesystem::path& path, const ImageF& dsm, const Grid& grid);

}  // namespace diastereo::dsm
