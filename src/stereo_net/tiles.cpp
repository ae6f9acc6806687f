// Windows, tiles, their blending weights and the paper's centre crop.
#include "diastereo/stereo_net/tiles.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/net/error.hpp"

namespace diastereo::stereo_net {
namespace {

using diastereo::net::NetErrorKind;
using diastereo::net::throw_net_error;

// Starts of windows of `tile` px covering [0, size) with at least `overlap` px shared by
// neighbours, spread evenly (floor(i·step) with step ≤ tile − overlap keeps the overlap).
std::vector<int> window_starts(int size, int tile, int overlap) {
  if (size <= tile) return {0};
  const int count = 1 + (size - tile + (tile - overlap) - 1) / (tile - overlap);
  std::vector<int> starts;
  for (int i = 0; i < count; ++i)
    starts.push_back(static_cast<int>(static_cast<long long>(i) * (size - tile) / (count - 1)));
  return starts;
}

std::string shape_list(const StereoMetadata& m) {
  std::string text;
  for (const InputShape& s : m.shapes)
    text += (text.empty() ? "" : ", ") + std::to_string(s.width) + "x" + std::to_string(s.height);
  return text;
}

// The tile size: the one asked for (checked against the export), else the largest shape; a
// dynamic export without a request runs the whole image in one window.
std::optional<InputShape> tile_shape(const StereoMetadata& m, const TileRequest& request) {
  if (!request.tile) {
    if (const InputShape* largest = largest_shape(m)) return *largest;
    return std::nullopt;
  }
  const InputShape& t = *request.tile;
  if (m.shapes.empty()) {
    if (t.width <= 0 || t.height <= 0 || t.width % m.size_multiple || t.height % m.size_multiple)
      throw_net_error(NetErrorKind::Usage, "tile ", t.width, "x", t.height,
                      " must be positive multiples of ", m.size_multiple,
                      " (diastereo.json \"size_multiple\")");
    return InputShape{t.width, t.height, "forward"};
  }
  for (const InputShape& s : m.shapes)
    if (s.width == t.width && s.height == t.height) return s;
  throw_net_error(NetErrorKind::Usage, "tile ", t.width, "x", t.height,
                  " is not a shape this export runs at (diastereo.json \"input_shapes\": ",
                  shape_list(m), "); a traced network runs only at its traced shapes");
}

// The network input of one window: the smallest exported shape holding it, or for a dynamic
// export the next multiples of size_multiple (the paper's InputPadder).
InputShape input_for(const StereoMetadata& m, const Window& w) {
  if (m.shapes.empty()) {
    const auto up = [&](int v) {
      return (v + m.size_multiple - 1) / m.size_multiple * m.size_multiple;
    };
    return {up(w.width), up(w.height), "forward"};
  }
  return *smallest_fitting(m, w.width, w.height);
}

// Weight of a pixel `inside` px from a tile side, ramping over `ramp` px after `skip` px of 0.
float ramp(int inside, int skip, int ramp_px) {
  if (inside < skip) return 0.f;
  if (ramp_px <= 0) return 1.f;
  return std::min(1.f, static_cast<float>(inside - skip + 0.5) / static_cast<float>(ramp_px));
}

}  // namespace

std::vector<Tile> plan_tiles(const StereoMetadata& metadata, int width, int height,
                             const TileRequest& request) {
  const std::optional<InputShape> size = tile_shape(metadata, request);
  const bool tiled = size && (width > size->width || height > size->height);
  if (request.overlap < 0 || request.reach < 0 ||
      (tiled && request.overlap >= std::min(size->width, size->height)))
    throw_net_error(NetErrorKind::Usage, "tile overlap ", request.overlap,
                    " must be at least 0 and smaller than the tile ", size->width, "x",
                    size->height);
  const int tile_w = size ? std::min(size->width, width) : width;
  const int tile_h = size ? std::min(size->height, height) : height;
  const int overlap_x = request.overlap + request.reach;
  if (size && width > size->width && overlap_x >= tile_w)
    throw_net_error(NetErrorKind::Input, "disparities up to ", request.reach,
                    " px need tiles that share ", request.reach, " + ", request.overlap,
                    " px along x, but the tiles are ", tile_w,
                    " px wide: export a wider shape (export_monster.py --shapes), or narrow "
                    "the disparity range");
  std::vector<Tile> tiles;
  for (const int y : window_starts(height, tile_h, request.overlap)) {
    for (const int x : window_starts(width, tile_w, overlap_x)) {
      Tile t;
      t.window = {x, y, tile_w, tile_h};
      t.shape = input_for(metadata, t.window);
      t.pad_left = (t.shape.width - tile_w) / 2;
      t.pad_top = (t.shape.height - tile_h) / 2;
      tiles.push_back(t);
    }
  }
  return tiles;
}

std::vector<float> tile_weights(const Tile& tile, int width, int height, int overlap, int reach) {
  const Window& w = tile.window;
  const bool inner_left = w.x > 0, inner_right = w.x + w.width < width;
  const bool inner_top = w.y > 0, inner_bottom = w.y + w.height < height;
  std::vector<float> wx(w.width, 1.f), wy(w.height, 1.f);
  for (int i = 0; i < w.width; ++i) {
    if (inner_left) wx[i] = std::min(wx[i], ramp(i, reach, overlap));
    if (inner_right) wx[i] = std::min(wx[i], ramp(w.width - 1 - i, 0, overlap));
  }
  for (int j = 0; j < w.height; ++j) {
    if (inner_top) wy[j] = std::min(wy[j], ramp(j, 0, overlap));
    if (inner_bottom) wy[j] = std::min(wy[j], ramp(w.height - 1 - j, 0, overlap));
  }
  std::vector<float> weights(static_cast<std::size_t>(w.width) * w.height);
  for (int j = 0; j < w.height; ++j)
    for (int i = 0; i < w.width; ++i)
      weights[static_cast<std::size_t>(j) * w.width + i] = wx[i] * wy[j];
  return weights;
}

Window centre_crop(int width, int height, int size) {
  if (size <= 0) return {0, 0, width, height};
  const int w = std::min(width, size), h = std::min(height, size);
  return {(width - w) / 2, (height - h) / 2, w, h};
}

}  // namespace diastereo::stereo_net
