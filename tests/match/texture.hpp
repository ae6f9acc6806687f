#pragma once
// Test images whose geometry is known exactly: a band-limited random texture given as a sum of
// sinusoids, so a shifted copy is an exact resampling, not an interpolation.

#include <cmath>
#include <random>
#include <vector>

#include "diastereo/core/image.hpp"

namespace diastereo::match::fixtures {

class SineTexture {
 public:
  // `waves` sinusoids, random orientations, wavelengths from 5 to 60 px, amplitudes ∝ 1/f.
  explicit SineTexture(unsigned seed, int waves = 300) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int k = 0; k < waves; ++k) {
      const double wavelength = 5.0 * std::pow(12.0, unit(rng));
      const double angle = 2 * M_PI * unit(rng);
      waves_.push_back({std::cos(angle) / wavelength, std::sin(angle) / wavelength,
                        2 * M_PI * unit(rng), wavelength / 60.0});
    }
  }

  double operator()(double x, double y) const {
    double v = 0;
    for (const Wave& w : waves_)
      v += w.amplitude * std::cos(2 * M_PI * (w.u * x + w.v * y) + w.phase);
    return v;
  }

  // Pixel (x, y) of the image shows the texture at (x − dx, y − dy): the content moves by
  // (dx, dy). Values around 1000 with a spread of a few hundred, like 11-bit imagery.
  ImageF render(int width, int height, double dx = 0, double dy = 0) const {
    ImageF out(width, height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        out(x, y) = static_cast<float>(1000.0 + 40.0 * (*this)(x - dx, y - dy));
    return out;
  }

 private:
  struct Wave {
    double u, v, phase, amplitude;
  };
  std::vector<Wave> waves_;
};

inline ImageF rotated_half_turn(const ImageF& image) {
  ImageF out(image.width(), image.height(), image.bands());
  for (int b = 0; b < image.bands(); ++b)
    for (int y = 0; y < image.height(); ++y)
      for (int x = 0; x < image.width(); ++x)
        out(image.width() - 1 - x, image.height() - 1 - y, b) = image(x, y, b);
  return out;
}

template <class T>
double median(std::vector<T> values) {
  if (values.empty()) return NAN;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace diastereo::match::fixtures
