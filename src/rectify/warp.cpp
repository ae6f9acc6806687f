#include "diastereo/rectify/warp.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "diastereo/core/error.hpp"
#include "diastereo/io/quicklook.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::rectify {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Keys' cubic convolution kernel with a = −0.5 (Catmull–Rom): weights of the taps at
// offsets −1, 0, 1, 2 from floor(x) for fraction t.
std::array<double, 4> keys_weights(double t) {
  const double t2 = t * t, t3 = t2 * t;
  return {-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1.0, -1.5 * t3 + 2.0 * t2 + 0.5 * t,
          0.5 * t3 - 0.5 * t2};
}

float sample_bicubic(const ImageF& img, int band, double x, double y) {
  const int w = img.width(), h = img.height();
  if (x < -0.5 || y < -0.5 || x > w - 0.5 || y > h - 0.5) return kNaN;
  const double fx = std::floor(x), fy = std::floor(y);
  const auto wx = keys_weights(x - fx), wy = keys_weights(y - fy);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const float* data = img.band_data(band);
  double sum = 0;
  for (int j = 0; j < 4; ++j) {
    const int yy = std::clamp(iy - 1 + j, 0, h - 1);  // edges replicate: defined up to ±0.5 px
    double row = 0;
    for (int i = 0; i < 4; ++i) {
      const float v = data[static_cast<std::size_t>(yy) * w + std::clamp(ix - 1 + i, 0, w - 1)];
      if (wx[i] != 0.0) row += wx[i] * v;
    }
    if (wy[j] != 0.0) sum += wy[j] * row;
  }
  return static_cast<float>(sum);  // a NaN tap makes the sum NaN: propagated on purpose
}

float sample_bilinear_zero(const ImageF& img, int band, double x, double y) {
  const int w = img.width(), h = img.height();
  const double fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const double tx = x - fx, ty = y - fy;
  const float* data = img.band_data(band);
  const auto at = [&](int c, int r) -> double {
    return c < 0 || r < 0 || c >= w || r >= h ? 0.0 : data[static_cast<std::size_t>(r) * w + c];
  };
  const double v = (1 - ty) * ((1 - tx) * at(ix, iy) + tx * at(ix + 1, iy)) +
                   ty * ((1 - tx) * at(ix, iy + 1) + tx * at(ix + 1, iy + 1));
  return static_cast<float>(std::clamp(std::trunc(v), 0.0, 255.0));
}

bool is_byte_range(const ImageF& img) {
  for (float v : img.values())
    if (!(v >= 0 && v <= 255 && v == std::floor(v))) return false;
  return true;
}

ImageF to_byte_range(const ImageF& img) {
  if (is_byte_range(img)) return img;
  const ImageU8 stretched = io::stretch_to_u8(img, 0.5, 99.5);
  ImageF out(img.width(), img.height(), img.bands());
  for (std::size_t i = 0; i < img.size(); ++i) out.data()[i] = stretched.data()[i];
  return out;
}

// Paper mode draws no data as 0, a grey level like any other (the paper's outside): canvas
// pixels whose bilinear support meets a masked source pixel are made NaN again here.
void blank_masked_on_canvas(ImageF& out, const ImageF& window, const Homography& to_canvas) {
  const Homography inverse = to_canvas.inverse();
  const auto masked = [&](int c, int r) {
    return c >= 0 && r >= 0 && c < window.width() && r < window.height() &&
           std::isnan(window(c, r, 0));
  };
  for (int v = 0; v < out.height(); ++v)
    for (int u = 0; u < out.width(); ++u) {
      const Point2 p = inverse.apply(Point2{double(u), double(v)});
      const int ix = static_cast<int>(std::floor(p.x)), iy = static_cast<int>(std::floor(p.y));
      if (masked(ix, iy) || masked(ix + 1, iy) || masked(ix, iy + 1) || masked(ix + 1, iy + 1))
        for (int b = 0; b < out.bands(); ++b) out(u, v, b) = kNaN;
    }
}

}  // namespace

const NameTable<WarpMode>& warp_mode_names() {
  static const NameTable<WarpMode> names("warp mode",
                                         {{WarpMode::Float, "float"}, {WarpMode::Paper, "paper"}});
  return names;
}

ImageF warp_image(const ImageF& source, const Homography& source_to_canvas, int width, int height,
                  WarpMode mode) {
  if (width <= 0 || height <= 0) throw_usage_error("canvas size ", width, "x", height, " is empty");
  const Homography inverse = source_to_canvas.inverse();
  const ImageF src = mode == WarpMode::Paper ? to_byte_range(source) : source;
  ImageF out(width, height, src.bands(), mode == WarpMode::Float ? kNaN : 0.0f);
  if (src.empty()) return out;
#pragma omp parallel for schedule(static)
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Point2 p = inverse.apply(Point2{double(u), double(v)});
      for (int b = 0; b < src.bands(); ++b)
        out(u, v, b) = mode == WarpMode::Float ? sample_bicubic(src, b, p.x, p.y)
                                               : sample_bilinear_zero(src, b, p.x, p.y);
    }
  return out;
}

ImageF warp_file(const std::filesystem::path& path, const Homography& source_to_canvas, int width,
                 int height, WarpMode mode, const mask::ImageMask& mask) {
  const io::RasterInfo info = io::raster_info(path);
  const Homography inverse = source_to_canvas.inverse();
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Point2 c : {Point2{-0.5, -0.5}, Point2{width - 0.5, -0.5},
                         Point2{width - 0.5, height - 0.5}, Point2{-0.5, height - 0.5}}) {
    const Point2 p = inverse.apply(c);  // affine maps send the canvas rectangle to a parallelogram
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  const int margin = 3;  // the bicubic kernel's reach
  const int wx0 = std::max(0, static_cast<int>(std::floor(x0)) - margin);
  const int wy0 = std::max(0, static_cast<int>(std::floor(y0)) - margin);
  const int wx1 = std::min(info.width, static_cast<int>(std::ceil(x1)) + margin + 1);
  const int wy1 = std::min(info.height, static_cast<int>(std::ceil(y1)) + margin + 1);
  if (wx1 <= wx0 || wy1 <= wy0)  // the canvas sees none of the source
    return ImageF(width, height, info.band_count(), mode == WarpMode::Float ? kNaN : 0.0f);
  io::ReadOptions read;
  read.window = Window{wx0, wy0, wx1 - wx0, wy1 - wy0};
  ImageF window = io::read_raster(path, read);
  const std::size_t masked = mask.blank(window, *read.window);
  // Window pixel (i, j) is source pixel (i + wx0, j + wy0).
  const Homography to_canvas = source_to_canvas * Homography::translation(wx0, wy0);
  ImageF out = warp_image(window, to_canvas, width, height, mode);
  if (mode == WarpMode::Paper && masked > 0) blank_masked_on_canvas(out, window, to_canvas);
  return out;
}

}  // namespace diastereo::rectify
