#pragma once
// How an image is cut into network inputs: one window when it fits an exported shape, else
// overlapping tiles of the largest shape (or the one asked for), each run at the smallest shape
// holding it, and blended back (a documented deviation: the paper centre-crops to 1024 px and
// never tiles; docs/design/monster-contract.md §4). Also the paper's centre crop. No LibTorch here.

#include <optional>
#include <string>
#include <vector>

#include "diastereo/stereo_net/metadata.hpp"
#include "diastereo/stereo_net/prepare.hpp"

namespace diastereo::stereo_net {

struct Tile {
  Window window;     // in the (cropped) image
  InputShape shape;  // the network input it is padded to
  int pad_left = 0, pad_top = 0;
};

struct TileRequest {
  std::optional<InputShape> tile;  // the tile size asked for (must be an exported shape)
  int overlap = 64;                // px between neighbouring tiles (at least)
  // The largest disparity asked of the network (px). A left pixel's match lies up to `reach` px
  // to its left, so along x neighbours share reach + overlap px and a tile's first `reach` px
  // after an inner left side get no weight: their match may lie in the left neighbour only.
  int reach = 0;
};

// The windows covering a width×height image. NetError(Usage) for a tile that is not one of the
// export's shapes (nor a multiple of size_multiple for a dynamic export), or an overlap that is
// negative or not smaller than the tile; NetError(Input) when tiles along x cannot share
// reach + overlap px (the disparities do not fit the exported shapes).
std::vector<Tile> plan_tiles(const StereoMetadata& metadata, int width, int height,
                             const TileRequest& request);

// The blending weight of each pixel of `tile` (window-sized, row-major). On a side that touches
// the image border the weight stays 1. On an inner side along y it ramps linearly over
// `overlap` px. Along x it follows the stereo geometry: a left pixel's match lies up to `reach`
// px to its left, so after a tile's inner left side the first `reach` px get weight 0 and the
// next `overlap` ramp up, while the inner right side ramps down over its last `overlap` px.
std::vector<float> tile_weights(const Tile& tile, int width, int height, int overlap, int reach);

// docs/design/monster-contract.md §2.2: a side longer than `size` is cut to `size`, centred
// (offset ⌊(W − size)/2⌋).
Window centre_crop(int width, int height, int size);

}  // namespace diastereo::stereo_net
