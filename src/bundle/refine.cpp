#include "diastereo/bundle/refine.hpp"

#include <cmath>
#include <vector>

namespace diastereo::bundle {
namespace {

bool inside(const Chip& chip, double x, double y, double margin) {
  const double cx = x - chip.origin.x, cy = y - chip.origin.y;
  return cx >= margin && cy >= margin && cx <= chip.pixels.width() - 1 - margin &&
         cy <= chip.pixels.height() - 1 - margin;
}

double sample(const Chip& chip, double x, double y) {
  return bilinear_clamped(chip.pixels, x - chip.origin.x, y - chip.origin.y);
}

// Zero-mean window values; false when one is not finite or the window is flat.
bool normalised(std::vector<double>& v) {
  double mean = 0;
  for (double x : v) {
    if (!std::isfinite(x)) return false;
    mean += x;
  }
  mean /= v.size();
  double norm = 0;
  for (double& x : v) x -= mean, norm += x * x;
  if (norm < 1e-6 * v.size()) return false;
  norm = std::sqrt(norm);
  for (double& x : v) x /= norm;
  return true;
}

}  // namespace

std::optional<Point2> refine_tie_point(const Chip& left, const Point2& pl, const Chip& right,
                                       const Point2& pr, const LocalAffine& m,
                                       const RefineOptions& options) {
  const int r = options.half_window;
  const double reach =
      r * (std::abs(m.a) + std::abs(m.b) + std::abs(m.c) + std::abs(m.d)) + options.search_px + 1;
  if (!inside(left, pl.x, pl.y, r + 1) || !inside(right, pr.x, pr.y, reach)) return std::nullopt;
  std::vector<double> t;
  for (int j = -r; j <= r; ++j)
    for (int i = -r; i <= r; ++i) t.push_back(sample(left, pl.x + i, pl.y + j));
  if (!normalised(t)) return std::nullopt;
  std::vector<double> w;
  w.reserve(t.size());
  auto score = [&](double dx, double dy) {
    w.clear();
    for (int j = -r; j <= r; ++j)
      for (int i = -r; i <= r; ++i)
        w.push_back(sample(right, pr.x + dx + m.a * i + m.b * j, pr.y + dy + m.c * i + m.d * j));
    if (!normalised(w)) return -1.0;
    double s = 0;
    for (std::size_t k = 0; k < t.size(); ++k) s += t[k] * w[k];
    return s;
  };
  // A 0.5-px grid over the search square, a 0.25-px one around its best (a third of the
  // correlations of a 0.25-px grid over the whole square: the peak of an 11-px window is
  // several pixels wide), then a parabola through the best and its neighbours on each axis.
  constexpr double kStep = 0.25;
  const int n = static_cast<int>(std::floor(options.search_px / (2 * kStep)));
  double best = -2, bx = 0, by = 0;
  for (int v = -n; v <= n; ++v)
    for (int u = -n; u <= n; ++u) {
      const double s = score(2 * u * kStep, 2 * v * kStep);
      if (s > best) best = s, bx = 2 * u * kStep, by = 2 * v * kStep;
    }
  const double cx = bx, cy = by;
  for (int v = -1; v <= 1; ++v)
    for (int u = -1; u <= 1; ++u) {
      if (u == 0 && v == 0) continue;
      const double s = score(cx + u * kStep, cy + v * kStep);
      if (s > best) best = s, bx = cx + u * kStep, by = cy + v * kStep;
    }
  if (best < options.min_ncc) return std::nullopt;
  // Parabola vertex through (−h, c, +h) samples; 0 when they do not bracket a maximum.
  auto vertex = [](double minus, double centre, double plus, double h) {
    const double curvature = minus - 2 * centre + plus;
    if (!(curvature < 0)) return 0.0;
    const double offset = 0.5 * (minus - plus) / curvature;
    return std::abs(offset) <= 1 ? offset * h : 0.0;
  };
  // Twice per axis: over the grid step, then over a fifth of it around that estimate, where
  // the correlation peak is nearly quadratic (one coarse parabola is biased towards the
  // samples by up to a tenth of a step).
  double x = bx, y = by;
  for (const double h : {kStep, kStep / 5}) {
    const double cx = score(x, y);
    x += vertex(score(x - h, y), cx, score(x + h, y), h);
    const double cy = score(x, y);
    y += vertex(score(x, y - h), cy, score(x, y + h), h);
  }
  if (std::abs(x) > options.search_px + kStep || std::abs(y) > options.search_px + kStep)
    return std::nullopt;
  return Point2{pr.x + x, pr.y + y};
}

}  // namespace diastereo::bundle
