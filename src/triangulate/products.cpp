#include "diastereo/triangulate/products.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/io/las.hpp"
#include "diastereo/io/quicklook.hpp"

namespace diastereo::triangulate {
namespace {

float bilinear_if_complete(const ImageF& map, const Point2& p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return NAN;
  const int x0 = static_cast<int>(std::floor(p.x)), y0 = static_cast<int>(std::floor(p.y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= map.width() || y0 + 1 >= map.height()) {
    // Exactly on the last row or column: the pixel itself.
    const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
    const bool on_pixel = std::abs(p.x - x) < 1e-9 && std::abs(p.y - y) < 1e-9;
    if (on_pixel && x >= 0 && y >= 0 && x < map.width() && y < map.height()) return map(x, y);
    return NAN;
  }
  const double fx = p.x - x0, fy = p.y - y0;
  const double a = map(x0, y0), b = map(x0 + 1, y0), c = map(x0, y0 + 1), d = map(x0 + 1, y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d));
}

// H·p, NaN on the line H sends to infinity (Homography::apply throws there, which an OpenMP
// loop must not).
Point2 apply_or_nan(const Homography& H, double x, double y) {
  const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  if (!(std::abs(w) > 1e-300)) return {NAN, NAN};
  return {(H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w, (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w};
}

// The pixel's grey value as LAS intensity: a panchromatic image's own digital number (11 or 12
// bits for Pléiades, WorldView), the mean of the bands of a colour one.
std::uint16_t intensity_of(const ImageF& image, int u, int v) {
  double sum = 0;
  for (int b = 0; b < image.bands(); ++b) sum += image(u, v, b);
  const double grey = sum / image.bands();
  if (!std::isfinite(grey)) return 0;
  return static_cast<std::uint16_t>(std::clamp(std::round(grey), 0.0, 65535.0));
}

io::LasLayout las_layout(int epsg) {
  io::LasLayout layout;
  layout.epsg = epsg;
  layout.extras = {{"epipolar_error", io::LasExtraType::Float32, "epipolar error (px)"},
                   {"pair_index", io::LasExtraType::UInt16, "stereo pair index"}};
  layout.system_identifier = "diastereo triangulate";
  return layout;
}

// Rows per chunk: ~64 k points of a 1000-px-wide tile, a 2.7 MB buffer at most per 1000 px.
constexpr int kRowsPerChunk = 64;

}  // namespace

std::uint64_t write_las_cloud(const std::filesystem::path& path, const RectifiedPoints& points,
                              const ImageF& colours, int pair_index) {
  const ImageU8 stretched = colours.empty() ? ImageU8() : io::stretch_to_u8(colours, 1, 99);
  const int w = points.height.width(), h = points.height.height();
  io::LasWriter writer(path, las_layout(points.epsg));
  io::LasPoints chunk;
  chunk.extras.resize(2);
  for (int v0 = 0; v0 < h; v0 += kRowsPerChunk) {
    chunk.clear();
    for (int v = v0; v < std::min(h, v0 + kRowsPerChunk); ++v)
      for (int u = 0; u < w; ++u) {
        if (!std::isfinite(points.height(u, v))) continue;
        chunk.xyz.insert(chunk.xyz.end(), {points.x(u, v), points.y(u, v), points.height(u, v)});
        chunk.extras[0].push_back(points.epipolar_error(u, v));
        chunk.extras[1].push_back(pair_index);
        chunk.point_source.push_back(static_cast<std::uint16_t>(pair_index));
        if (stretched.empty()) continue;
        chunk.intensity.push_back(intensity_of(colours, u, v));
        for (int c = 0; c < 3; ++c)  // 8 → 16 bits: 255 becomes 65535
          chunk.rgb.push_back(257 * stretched(u, v, std::min(c, stretched.bands() - 1)));
      }
    writer.write(chunk);
  }
  writer.close();
  return writer.count();
}

io::PlyCloud make_cloud(const RectifiedPoints& points, const ImageF& colours) {
  io::PlyCloud cloud;
  cloud.epsg = points.epsg;
  cloud.extra_names = {"epipolar_error"};
  cloud.extras.resize(1);
  const ImageU8 stretched = colours.empty() ? ImageU8() : io::stretch_to_u8(colours, 1, 99);
  const int w = points.height.width(), h = points.height.height();
  cloud.xyz.reserve(std::size_t(points.counts.points) * 3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!std::isfinite(points.height(u, v))) continue;
      cloud.xyz.insert(cloud.xyz.end(), {points.x(u, v), points.y(u, v), points.height(u, v)});
      cloud.extras[0].push_back(points.epipolar_error(u, v));
      if (stretched.empty()) continue;
      for (int c = 0; c < 3; ++c)
        cloud.rgb.push_back(stretched(u, v, std::min(c, stretched.bands() - 1)));
    }
  return cloud;
}

ImageF heights_on_left_grid(const ImageF& rectified_height, const Homography& h_left,
                            const Box& box) {
  const int x0 = static_cast<int>(std::floor(box.x)), y0 = static_cast<int>(std::floor(box.y));
  const int w = static_cast<int>(std::ceil(box.x + box.width)) - x0;
  const int h = static_cast<int>(std::ceil(box.y + box.height)) - y0;
  ImageF out(std::max(w, 0), std::max(h, 0), 1, NAN);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < out.height(); ++j)
    for (int i = 0; i < out.width(); ++i)
      out(i, j) = bilinear_if_complete(rectified_height, apply_or_nan(h_left, x0 + i, y0 + j));
  return out;
}

}  // namespace diastereo::triangulate
