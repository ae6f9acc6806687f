#pragma once
// A dense multi-band raster in memory, band-sequential (all of band 0, then band 1, ...), rows
// top to bottom. Band-sequential keeps each band contiguous, which is what per-band algorithms
// (census, SGM, warping) and GDAL's band I/O want.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo {

template <class T>
class Image {
 public:
  using value_type = T;

  Image() = default;
  Image(int width, int height, int bands = 1, T fill = T{})
      : width_(checked_dim(width, "width")),
        height_(checked_dim(height, "height")),
        bands_(checked_dim(bands, "bands")),
        data_(static_cast<std::size_t>(width_) * height_ * bands_, fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  int bands() const { return bands_; }
  std::size_t band_size() const { return static_cast<std::size_t>(width_) * height_; }
  std::size_t size() const { return data_.size(); }
  bool empty() const { return data_.empty(); }

  T& operator()(int x, int y, int band = 0) { return data_[index(x, y, band)]; }
  const T& operator()(int x, int y, int band = 0) const { return data_[index(x, y, band)]; }

  T* band_data(int band) { return data_.data() + band * band_size(); }
  const T* band_data(int band) const { return data_.data() + band * band_size(); }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::vector<T>& values() { return data_; }
  const std::vector<T>& values() const { return data_; }

 private:
  static int checked_dim(int value, const char* what) {
    if (value < 0) throw_usage_error("image ", what, " must be >= 0, got ", value);
    return value;
  }
  std::size_t index(int x, int y, int band) const {
    return (static_cast<std::size_t>(band) * height_ + y) * width_ + x;
  }

  int width_ = 0;
  int height_ = 0;
  int bands_ = 0;
  std::vector<T> data_;
};

// Bilinear interpolation of band 0 at continuous pixel coordinates (integers at pixel centres),
// clamped to the image: beyond the edge the edge values continue. Needs at least 2×2 pixels.
template <class T>
double bilinear_clamped(const Image<T>& img, double x, double y) {
  const int w = img.width(), h = img.height();
  x = x < 0 ? 0 : (x > w - 1 ? w - 1 : x);
  y = y < 0 ? 0 : (y > h - 1 ? h - 1 : y);
  const int c = static_cast<int>(x) < w - 2 ? static_cast<int>(x) : w - 2;
  const int r = static_cast<int>(y) < h - 2 ? static_cast<int>(y) : h - 2;
  const double fx = x - c, fy = y - r;
  const double top = img(c, r) + fx * (double(img(c + 1, r)) - img(c, r));
  const double bottom = img(c, r + 1) + fx * (double(img(c + 1, r + 1)) - img(c, r + 1));
  return top + fy * (bottom - top);
}

using ImageF = Image<float>;
using ImageU8 = Image<std::uint8_t>;
using ImageU16 = Image<std::uint16_t>;

}  // namespace diastereo
