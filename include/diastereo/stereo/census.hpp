#pragma once
// Census transform (Zabih & Woodfill), the matching cost s2p's MGM runs with
// (docs/design/s2p-behaviour.md §4.2): every pixel gets a bit string saying which neighbours of its
// window are brighter than it; two pixels match as well as their strings agree (Hamming distance).
// It ignores gain and offset differences between the images, which is why satellite pipelines
// prefer it.

#include <cstdint>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/image.hpp"

namespace diastereo::stereo {

// Window size in pixels, both odd. 5×5 is s2p's default (24 bits); the largest is 9×7
// (62 bits), libSGM's largest, so a code always fits a 64-bit word.
struct CensusWindow {
  int width = 5;
  int height = 5;
};

// Bits of one code: every pixel of the window but the centre.
int census_bits(const CensusWindow& window);

// Error(Usage) unless both sides are odd, width in 3..9 and height in 3..7.
void check_census_window(const CensusWindow& window);

struct CensusImage {
  Image<std::uint64_t> codes;  // bit b: the b-th neighbour (row-major, centre skipped) > centre
  ImageU8 valid;               // 1 where the image value is finite, 0 at NaN (no data)
};

// Neighbours outside the image or NaN compare as "not brighter" (bit 0): for non-negative
// images that is exactly what s2p gets by setting NaN to 0 (docs/design/s2p-behaviour.md
// §4.2 step 1).
CensusImage census_transform(const ImageF& image, const CensusWindow& window,
                             const Execution& execution = {});

}  // namespace diastereo::stereo
