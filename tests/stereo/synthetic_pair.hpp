#pragma once
// Rectified pairs with a known disparity for the matcher's unit tests. The texture is a sum of
// random plane waves (band-limited, up to 0.3 cycles/px), so it can be sampled exactly at any
// sub-pixel position: the right image is the left one moved by the disparity, with no
// interpolation error.

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "diastereo/core/image.hpp"

namespace diastereo::stereo::test {

class Texture {
 public:
  explicit Texture(unsigned seed, int waves = 48) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> angle(0, 2 * M_PI), freq(0.04, 0.3), phase(0, 2 * M_PI);
    for (int i = 0; i < waves; ++i) {
      const double a = angle(rng), f = freq(rng);
      waves_.push_back({2 * M_PI * f * std::cos(a), 2 * M_PI * f * std::sin(a), phase(rng)});
    }
  }
  double operator()(double x, double y) const {
    double sum = 0;
    for (const Wave& w : waves_) sum += std::sin(w.kx * x + w.ky * y + w.phase);
    return 1000 + 60 * sum / std::sqrt(static_cast<double>(waves_.size()));
  }

 private:
  struct Wave {
    double kx, ky, phase;
  };
  std::vector<Wave> waves_;
};

struct Pair {
  ImageF left, right;
  ImageF truth;  // disparity of every left pixel; NaN where the right view does not see it
};

inline ImageF render(int w, int h, const std::function<double(int, int)>& f) {
  ImageF img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img(x, y) = static_cast<float>(f(x, y));
  return img;
}

// d(u) = a + b·u on the whole image: right(x) = left(u) with x = u − d(u).
inline Pair slanted_pair(int w, int h, double a, double b, unsigned seed = 1) {
  const Texture t(seed);
  Pair p;
  p.left = render(w, h, [&](int x, int y) { return t(x, y); });
  p.right = render(w, h, [&](int x, int y) { return t((x + a) / (1 - b), y); });
  p.truth = render(w, h, [&](int u, int) { return a + b * u; });
  return p;
}

// A square [x0, x1) × [y0, y1) at disparity `front` over a background at `back` < front, with
// its own texture. Left pixels in [x0 − (front − back), x0) of the square's rows are hidden
// behind the square in the right view: their truth is NaN.
inline Pair occlusion_pair(int w, int h, int x0, int x1, int y0, int y1, double back,
                           double front) {
  const Texture bg(3), fg(4);
  const auto in_square_rows = [&](int y) { return y >= y0 && y < y1; };
  Pair p;
  p.left = render(w, h, [&](int x, int y) {
    return in_square_rows(y) && x >= x0 && x < x1 ? fg(x, y) : bg(x, y);
  });
  p.right = render(w, h, [&](int x, int y) {
    const double u = x + front;  // the square is seen where x + front falls inside it
    return in_square_rows(y) && u >= x0 && u < x1 ? fg(u, y) : bg(x + back, y);
  });
  const double gap = front - back;
  p.truth = render(w, h, [&](int x, int y) {
    if (!in_square_rows(y)) return back;
    if (x >= x0 && x < x1) return front;
    return x >= x0 - gap && x < x0 ? std::nan("") : back;
  });
  return p;
}

}  // namespace diastereo::stereo::test
