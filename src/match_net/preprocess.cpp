// Input geometry of keypoint models: the long-side resize rule, padding, the way back to full
// resolution and the choice of keypoints. Pure arithmetic, no LibTorch.
#include "diastereo/match_net/preprocess.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/net/error.hpp"

namespace diastereo::match_net {

using net::NetErrorKind;
using net::throw_net_error;
namespace {

// kornia.geometry.transform._side_to_image_size(side="long") in double precision, as Python
// computes it: the short side is truncated, not rounded, so we match LightGlue to the pixel.
std::array<int, 2> long_side_size(int long_side, int width, int height) {
  if (long_side <= 0) return {width, height};
  const double aspect = static_cast<double>(width) / static_cast<double>(height);
  if (aspect < 1.0) return {static_cast<int>(long_side * aspect), long_side};
  return {long_side, static_cast<int>(long_side / aspect)};
}

int round_up(int value, int multiple) {
  return (value + multiple - 1) / multiple * multiple;
}

std::array<int, 2> padded_size(const ModelMetadata& metadata, int width, int height) {
  if (!metadata.tile_size) {
    const int stride = std::max(metadata.stride, 1);
    return {round_up(width, stride), round_up(height, stride)};
  }
  const auto [tile_w, tile_h] = *metadata.tile_size;
  if (width > tile_w || height > tile_h) {
    throw_net_error(NetErrorKind::Input, "the image resized to ", width, "x", height,
                    " does not fit the model's fixed input ", tile_w, "x", tile_h,
                    " (diastereo.json \"tile_size\"); use a model exported for a larger tile or "
                    "a smaller \"long_side\"");
  }
  return {tile_w, tile_h};
}

bool inside_resized(const InputPlan& plan, float x, float y) {
  // Pixel k covers [k - 0.5, k + 0.5): a keypoint there belongs to the image, past the last
  // pixel it belongs to the padding. NaN fails every comparison and is dropped too.
  return x >= -0.5f && y >= -0.5f && x < plan.resized_width - 0.5f &&
         y < plan.resized_height - 0.5f;
}

bool mask_allows(const InputPlan& plan, std::span<const float> mask, float x, float y) {
  if (mask.empty()) return true;
  const auto [fx, fy] = to_full_image(plan, x, y);
  // The full-resolution pixel whose area holds the keypoint.
  const int col = std::clamp(static_cast<int>(std::floor(fx + 0.5)), 0, plan.width - 1);
  const int row = std::clamp(static_cast<int>(std::floor(fy + 0.5)), 0, plan.height - 1);
  return mask[static_cast<std::size_t>(row) * plan.width + col] != 0.f;
}

// Keeps the `count` strongest of `kept`; a total order (score, then index) makes ties
// deterministic. The result is sorted by index again so the model's order survives.
void keep_strongest(std::vector<std::size_t>& kept, std::span<const float> scores,
                    std::size_t count) {
  std::sort(kept.begin(), kept.end(), [&](std::size_t a, std::size_t b) {
    return scores[a] != scores[b] ? scores[a] > scores[b] : a < b;
  });
  kept.resize(count);
  std::sort(kept.begin(), kept.end());
}

}  // namespace

InputPlan plan_input(const ModelMetadata& metadata, int width, int height) {
  if (width <= 0 || height <= 0) {
    throw_net_error(NetErrorKind::Usage, "image size must be positive, not ", width, "x", height);
  }
  InputPlan plan;
  plan.width = width;
  plan.height = height;
  const auto [rw, rh] = long_side_size(metadata.long_side, width, height);
  if (rw <= 0 || rh <= 0) {
    throw_net_error(NetErrorKind::Input, "a ", width, "x", height, " image resized to long side ",
                    metadata.long_side, " would have no rows or columns");
  }
  plan.resized_width = rw;
  plan.resized_height = rh;
  plan.scale_x = static_cast<double>(rw) / width;
  plan.scale_y = static_cast<double>(rh) / height;
  const auto [iw, ih] = padded_size(metadata, rw, rh);
  plan.input_width = iw;
  plan.input_height = ih;
  return plan;
}

std::array<double, 2> to_full_image(const InputPlan& plan, double x, double y) {
  return {(x + 0.5) / plan.scale_x - 0.5, (y + 0.5) / plan.scale_y - 0.5};
}

std::vector<std::size_t> select_keypoints(const InputPlan& plan, std::span<const float> xy,
                                          std::span<const float> scores,
                                          std::span<const float> mask, int max_keypoints) {
  if (xy.size() != 2 * scores.size()) {
    throw_net_error(NetErrorKind::Usage, "select_keypoints: ", xy.size() / 2, " keypoints but ",
                    scores.size(), " scores");
  }
  if (!mask.empty() && mask.size() != static_cast<std::size_t>(plan.width) * plan.height) {
    throw_net_error(NetErrorKind::Usage, "the mask has ", mask.size(), " values; the ", plan.width,
                    "x", plan.height, " image needs ", plan.width * plan.height);
  }
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    const float x = xy[2 * i], y = xy[2 * i + 1];
    if (std::isfinite(scores[i]) && inside_resized(plan, x, y) && mask_allows(plan, mask, x, y)) {
      kept.push_back(i);
    }
  }
  if (max_keypoints > 0 && kept.size() > static_cast<std::size_t>(max_keypoints)) {
    keep_strongest(kept, scores, static_cast<std::size_t>(max_keypoints));
  }
  return kept;
}

}  // namespace diastereo::match_net
