#include "diastereo/triangulate/isolated_points.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo::triangulate {
namespace {

bool has_point(const RectifiedPoints& p, int u, int v) {
  return std::isfinite(p.height(u, v));
}

double distance_3d(const RectifiedPoints& p, int u0, int v0, int u1, int v1) {
  return std::hypot(p.x(u0, v0) - p.x(u1, v1), p.y(u0, v0) - p.y(u1, v1),
                    double(p.height(u0, v0)) - p.height(u1, v1));
}

int neighbours_within(const RectifiedPoints& p, int u, int v, int window, double radius) {
  const int w = p.height.width(), h = p.height.height();
  int count = 0;
  for (int y = std::max(0, v - window); y <= std::min(h - 1, v + window); ++y)
    for (int x = std::max(0, u - window); x <= std::min(w - 1, u + window); ++x)
      count += has_point(p, x, y) && distance_3d(p, u, v, x, y) < radius;
  return count;
}

// One mercy sweep: restores rejected points next to a kept one; true when any was restored.
// Sweeping in place in a fixed order is deterministic and converges to the same fixed point.
bool restore_next_to_kept(const RectifiedPoints& p, std::vector<std::uint8_t>& rejected,
                          double radius) {
  const int w = p.height.width(), h = p.height.height();
  bool changed = false;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!rejected[std::size_t(v) * w + u]) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = u + dx, y = v + dy;
          if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= w || y >= h) continue;
          if (!has_point(p, x, y) || rejected[std::size_t(y) * w + x]) continue;
          if (distance_3d(p, u, v, x, y) < radius) {
            rejected[std::size_t(v) * w + u] = 0;
            changed = true;
            dy = dx = 2;  // leave both loops
          }
        }
    }
  return changed;
}

}  // namespace

double grid_gsd(const RectifiedPoints& p) {
  std::vector<double> steps;
  const int w = p.height.width(), h = p.height.height();
  const int row_step = std::max(1, h / 64);
  for (int v = 0; v < h; v += row_step)
    for (int u = 0; u + 1 < w; ++u)
      if (has_point(p, u, v) && has_point(p, u + 1, v))
        steps.push_back(std::hypot(p.x(u, v) - p.x(u + 1, v), p.y(u, v) - p.y(u + 1, v)));
  if (steps.empty()) return 0;
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  return steps[steps.size() / 2];
}

std::int64_t remove_isolated_points(RectifiedPoints& p, const IsolatedPointFilter& f,
                                    const Execution& execution) {
  if (f.radius_m <= 0) return 0;
  if (f.min_count < 1) throw_usage_error("the 3D filter needs a minimum count >= 1");
  const double gsd = f.gsd_m > 0 ? f.gsd_m : grid_gsd(p);
  if (!(gsd > 0)) return 0;
  const int window = static_cast<int>(std::ceil(f.radius_m / gsd));
  if (window > 64)
    throw_usage_error("the 3D filter radius ", f.radius_m, " m is ", window,
                      " grid steps; use a radius of at most 64 ground sampling distances");
  const int w = p.height.width(), h = p.height.height();
  std::vector<std::uint8_t> rejected(std::size_t(w) * h, 0);
#pragma omp parallel for schedule(dynamic, 4) num_threads(execution.resolved_threads())
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (has_point(p, u, v))
        rejected[std::size_t(v) * w + u] =
            neighbours_within(p, u, v, window, f.radius_m) < f.min_count;
  while (restore_next_to_kept(p, rejected, f.radius_m)) {
  }
  std::int64_t removed = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (rejected[std::size_t(v) * w + u]) {
        p.height(u, v) = NAN;
        p.x(u, v) = p.y(u, v) = NAN;
        ++removed;
      }
  return removed;
}

}  // namespace diastereo::triangulate
