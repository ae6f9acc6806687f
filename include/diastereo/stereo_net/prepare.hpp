#pragma once
// The network input of MonSter as the paper's evaluation prepares it
// (docs/design/monster-contract.md §2.2): NaN → 0, a panchromatic band copied to 3 channels (the
// first 3 bands of a multispectral image), to [0, 1] by "divide by 255 if the maximum is exactly
// 255, else min–max over all channels together", then onto the model's value range (× 255). The
// statistics are always those of the whole image, never of a tile. No LibTorch here.

#include <string>
#include <vector>

#include "diastereo/stereo_net/metadata.hpp"

namespace diastereo::stereo_net {

// An image crossing the library boundary: channel-planar floats, data[(c·height + y)·width + x];
// NaN marks no data.
struct PlanarImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> data;
  float at(int c, int x, int y) const {
    return data[(static_cast<std::size_t>(c) * height + y) * width + x];
  }
};

struct Normalization {
  enum class Rule {
    Paper,       // docs/design/monster-contract.md §2.2
    Percentile,  // clip to the [low, high] percentiles of the finite values, then stretch
  } rule = Rule::Paper;
  double low_percent = 1, high_percent = 99;
};

// "paper" or "percentile:P1,P99"; NetError(Usage) otherwise.
Normalization parse_normalization(const std::string& text);

// What was applied to one image (for the sidecar).
struct NormalizationStats {
  std::string rule;          // "divide-255", "min-max" or "percentile"
  double low = 0, high = 0;  // the values mapped onto 0 and 1
};

// The image with `channels` channels in the model's value range, NaN replaced by 0 (first).
// NetError(Input) for a 2-band image or an empty one.
PlanarImage prepare_image(const PlanarImage& image, const StereoMetadata& metadata,
                          const Normalization& normalization, NormalizationStats* stats = nullptr);

// The window [x, x + width) × [y, y + height) of `image`, extended by replicating its edge
// pixels to shape_width × shape_height, centred as InputPadder(mode="sintel"): left =
// ⌊(shape_width − width)/2⌋, top likewise (docs/design/monster-contract.md §2.2).
struct Window {
  int x = 0, y = 0, width = 0, height = 0;
};
PlanarImage pad_window(const PlanarImage& image, const Window& window, int shape_width,
                       int shape_height);

}  // namespace diastereo::stereo_net
