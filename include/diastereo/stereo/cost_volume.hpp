#pragma once
// The matching-cost volume: for every rectified left pixel p and every candidate disparity d
// of p's search window, the Hamming distance between the census codes of left (u, v) and right
// (u − d, v) (docs/architecture.md §3 sign). Costs are 8-bit (a code has at most 62 bits) and
// contiguous in d, so the aggregation streams them with SIMD loads.

#include <cstdint>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/stereo/census.hpp"
#include "diastereo/stereo/volume_buffer.hpp"

namespace diastereo::stereo {

// Slots per pixel are rounded up to this many so every cost vector is a whole number of SIMD
// registers (8 × 16-bit lanes of SSE2); the extra slots are candidates outside the window.
inline constexpr int kSlotAlign = 8;

// Every pixel p searches the integer disparities lo(p) … hi(p). They are stored in `span`
// slots starting at lo(p); span is the same for all pixels (the widest window, rounded up to
// kSlotAlign), so slot k of p is the disparity lo(p) + k.
struct DisparityWindows {
  int width = 0, height = 0;
  int span = 0;
  int d_min = 0, d_max = 0;  // the union of all windows
  std::vector<int> lo, hi;   // per pixel, row-major

  bool uniform = false;  // every pixel has the same window (no per-pixel bounds)

  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
};

// The same window [d_min, d_max] everywhere (the rectification's range). Error(Usage) when
// d_min > d_max.
DisparityWindows uniform_windows(int width, int height, int d_min, int d_max);

// Per-pixel windows [floor(min(p)), ceil(max(p))] from bounds rasters (coarse-to-fine); NaN in
// either raster falls back to [fallback_min, fallback_max]. Error(Input) when the rasters
// differ in size from width × height or a pixel has min > max.
DisparityWindows windows_from_bounds(const ImageF& min, const ImageF& max, int fallback_min,
                                     int fallback_max);

// The slots per pixel a window width needs (rounded up to kSlotAlign).
int padded_span(int window_width);

struct CostVolume {
  int width = 0, height = 0, span = 0;
  int max_cost = 0;  // the number of census bits: the cost of an impossible candidate
  VolumeBuffer<std::uint8_t> cost;  // (y·width + x)·span + k

  const std::uint8_t* at(int x, int y) const {
    return cost.data() + (static_cast<std::size_t>(y) * width + x) * span;
  }
};

// Census Hamming costs. A candidate whose right pixel is outside the image or NaN, or whose
// slot lies beyond hi(p), costs max_cost (no such match can exist). A NaN left pixel gets cost
// 0 at its first two slots and max_cost elsewhere: s2p shrinks its range to [dm, dm + 1]
// (docs/design/s2p-behaviour.md §4.2 step 1), which stops the paths from carrying information
// across no-data areas; its disparity is NaN in the end.
CostVolume census_cost_volume(const CensusImage& left, const CensusImage& right, int census_bits,
                              const DisparityWindows& windows, const Execution& execution = {});

}  // namespace diastereo::stereo
