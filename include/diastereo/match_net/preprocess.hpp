#pragma once
// The geometry of a keypoint model's input: how a full image becomes the network input (resize
// so the long side has the model's length, then pad right and bottom to its stride) and how
// keypoints come back. All coordinates follow docs/architecture.md §3: an integer is a pixel
// centre. This part needs no LibTorch, so callers can plan memory and tiles with it.

#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "diastereo/match_net/metadata.hpp"

namespace diastereo::match_net {

// An image crossing the library boundary: channel-planar floats,
// data[(c * height + y) * width + x]. `range` is what black and white are in these values; the
// runner maps it linearly onto the model's value_range (the default suits 8-bit images).
struct ImageBuffer {
  int width = 0, height = 0, channels = 0;
  std::vector<float> data;
  std::array<float, 2> range{0.f, 255.f};
};

struct InputPlan {
  int width = 0, height = 0;                  // the full image
  int resized_width = 0, resized_height = 0;  // after the long-side rule
  int input_width = 0, input_height = 0;      // the network input, padding included
  double scale_x = 1, scale_y = 1;            // resized / full, per axis
};

// kornia's resize(side="long") rule, which LightGlue uses: the long side becomes `long_side` and
// the other one `int(long_side / aspect)` (truncated, not rounded), so the two axes have slightly
// different scales. Throws NetError(Input) when the image cannot fit a fixed-shape model.
InputPlan plan_input(const ModelMetadata& metadata, int width, int height);

// A network-input coordinate back in the full image: k_full = (k + 0.5) / scale - 0.5, the rule
// that keeps pixel centres on pixel centres.
std::array<double, 2> to_full_image(const InputPlan& plan, double x, double y);

// The keypoints to keep, as indices into the model's output (given in network-input
// coordinates, xy of n×2): inside the resized image (not in the padding), finite, where `mask`
// (full resolution, width×height, nonzero = keep; empty = everywhere) allows, then the
// `max_keypoints` strongest (0: all; equal scores keep the earlier keypoint). The indices are
// increasing, so the model's order is kept.
std::vector<std::size_t> select_keypoints(const InputPlan& plan, std::span<const float> xy,
                                          std::span<const float> scores,
                                          std::span<const float> mask, int max_keypoints);

}  // namespace diastereo::match_net
