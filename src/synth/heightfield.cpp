#include "diastereo/synth/heightfield.hpp"

#include <algorithm>
#include <cmath>

namespace diastereo::synth {

HeightField::HeightField(double origin_e, double origin_n, double gsd, const Image<float>& dsm)
    : dsm_(dsm),
      origin_e_(origin_e),
      origin_n_(origin_n),
      gsd_(gsd),
      width_(dsm.width()),
      height_(dsm.height()) {
  const auto [lo, hi] = std::minmax_element(dsm.values().begin(), dsm.values().end());
  min_h_ = *lo - 0.01;
  max_h_ = *hi + 0.01;
  const int bw = (width_ + kBlock - 1) / kBlock, bh = (height_ + kBlock - 1) / kBlock;
  block_max_ = Image<float>(bw, bh, 1, -1e30f);
  for (int r = 0; r < height_; ++r)
    for (int c = 0; c < width_; ++c)
      // A cell influences the bilinear surface up to one cell away: feed its neighbours' blocks.
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int bc = std::clamp((c + dc) / kBlock, 0, bw - 1),
                    br = std::clamp((r + dr) / kBlock, 0, bh - 1);
          block_max_(bc, br) = std::max(block_max_(bc, br), dsm(c, r));
        }
}

double HeightField::height(double e, double n) const {
  return bilinear_clamped(dsm_, grid_x(e), grid_y(n));
}

Eigen::Vector3d HeightField::normal(double e, double n) const {
  const double x = grid_x(e), y = grid_y(n);
  const bool inside_x = x > 0 && x<width_ - 1, inside_y = y> 0 && y < height_ - 1;
  const double xc = std::clamp(x, 0.0, width_ - 1.0), yc = std::clamp(y, 0.0, height_ - 1.0);
  const int c = std::min(static_cast<int>(xc), width_ - 2),
            r = std::min(static_cast<int>(yc), height_ - 2);
  const double fx = xc - c, fy = yc - r;
  // Derivatives of the bilinear patch; the extended border is flat across its normal.
  const double dhdx =
      inside_x
          ? ((1 - fy) * (dsm_(c + 1, r) - dsm_(c, r)) + fy * (dsm_(c + 1, r + 1) - dsm_(c, r + 1)))
          : 0.0;
  const double dhdy =
      inside_y
          ? ((1 - fx) * (dsm_(c, r + 1) - dsm_(c, r)) + fx * (dsm_(c + 1, r + 1) - dsm_(c + 1, r)))
          : 0.0;
  // Grid x grows east, grid y grows south: dh/dE = dhdx / gsd, dh/dN = −dhdy / gsd.
  return Eigen::Vector3d(-dhdx / gsd_, dhdy / gsd_, 1.0).normalized();
}

void HeightField::nearest_cell(double e, double n, int& col, int& row) const {
  col = std::clamp(static_cast<int>(std::lround(grid_x(e))), 0, width_ - 1);
  row = std::clamp(static_cast<int>(std::lround(grid_y(n))), 0, height_ - 1);
}

double HeightField::block_max(double e, double n) const {
  const int c = std::clamp(static_cast<int>(std::floor(grid_x(e) + 0.5)), 0, width_ - 1);
  const int r = std::clamp(static_cast<int>(std::floor(grid_y(n) + 0.5)), 0, height_ - 1);
  return block_max_(c / kBlock, r / kBlock);
}

// How far (in ray parameter) the ray at `s` may advance without any risk of meeting the
// surface: to where it leaves the current block, or where it sinks to the block's maximum.
double HeightField::safe_advance(const Ray& ray, double s) const {
  const Eigen::Vector3d p = ray.origin + s * ray.direction;
  const double gx = grid_x(p.x()), gy = grid_y(p.y());
  const int bw = block_max_.width(), bh = block_max_.height();
  const int bc = std::clamp(static_cast<int>(std::floor((gx + 0.5) / kBlock)), 0, bw - 1);
  const int br = std::clamp(static_cast<int>(std::floor((gy + 0.5) / kBlock)), 0, bh - 1);
  const double top = block_max_(bc, br);
  if (p.z() <= top) return 0.0;
  double limit = ray.direction.z() < 0 ? (top - p.z()) / ray.direction.z() : 1e300;
  // Block edges in grid coordinates; the edge blocks extend beyond the grid (clamped heights).
  const double x0 = bc == 0 ? -1e300 : bc * kBlock - 0.5,
               x1 = bc == bw - 1 ? 1e300 : (bc + 1) * kBlock - 0.5;
  const double y0 = br == 0 ? -1e300 : br * kBlock - 0.5,
               y1 = br == bh - 1 ? 1e300 : (br + 1) * kBlock - 0.5;
  const double vx = ray.direction.x() / gsd_,
               vy = -ray.direction.y() / gsd_;  // grid units per unit s
  if (vx > 0) limit = std::min(limit, (x1 - gx) / vx);
  if (vx < 0) limit = std::min(limit, (x0 - gx) / vx);
  if (vy > 0) limit = std::min(limit, (y1 - gy) / vy);
  if (vy < 0) limit = std::min(limit, (y0 - gy) / vy);
  return std::max(0.0, limit);
}

std::optional<Eigen::Vector3d> HeightField::intersect(const Ray& ray) const {
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.direction;
  if (d.z() >= 0) return std::nullopt;
  const double s_top = (max_h_ - o.z()) / d.z(), s_bottom = (min_h_ - o.z()) / d.z();
  const double horizontal = std::hypot(d.x(), d.y());
  // Fine steps of a third of a cell horizontally; rays near nadir cross the range in one step.
  const double fine =
      horizontal > 1e-12 ? std::min(gsd_ / 3.0 / horizontal, s_bottom - s_top) : s_bottom - s_top;
  const auto gap = [&](double s) {
    const Eigen::Vector3d p = o + s * d;
    return p.z() - height(p.x(), p.y());
  };
  double s = s_top, g = gap(s);
  while (s < s_bottom) {
    const double skip = safe_advance(ray, s);
    if (skip > fine) {
      s += skip + 1e-9 * fine;  // just past the block edge, so the next block is looked up
      g = gap(s);
      continue;
    }
    const double next = std::min(s + fine, s_bottom);
    const double g_next = gap(next);
    if (g_next <= 0) {
      // gap(a) > 0 ≥ gap(b): bisect to 1/4096 of a step (< 1e-4 m), then one secant step.
      double a = s, b = next, ga = g, gb = g_next;
      for (int i = 0; i < 12; ++i) {
        const double m = 0.5 * (a + b), gm = gap(m);
        if (gm > 0)
          a = m, ga = gm;
        else
          b = m, gb = gm;
      }
      const double t = ga - gb > 0 ? ga / (ga - gb) : 1.0;
      const Eigen::Vector3d hit = o + (a + t * (b - a)) * d;
      return Eigen::Vector3d(hit.x(), hit.y(), height(hit.x(), hit.y()));
    }
    s = next;
    g = g_next;
  }
  return std::nullopt;
}

bool HeightField::sees_sky(const Eigen::Vector3d& point, const Eigen::Vector3d& to_sun) const {
  if (to_sun.z() <= 0) return false;
  const double horizontal = std::hypot(to_sun.x(), to_sun.y());
  if (horizontal < 1e-9) return true;
  const double step = gsd_ / 2.0 / horizontal, coarse = kBlock * gsd_ * 0.5 / horizontal;
  const double s_end = (max_h_ - point.z()) / to_sun.z();
  for (double s = step; s < s_end;) {
    const Eigen::Vector3d p = point + s * to_sun, q = point + (s + coarse) * to_sun;
    // Rising towards the sun, the ray is lowest at p: skip blocks it clears there.
    if (p.z() > block_max(p.x(), p.y()) && p.z() > block_max(q.x(), q.y()) &&
        p.z() > block_max(p.x(), q.y()) && p.z() > block_max(q.x(), p.y())) {
      s += coarse;
      continue;
    }
    if (p.z() < height(p.x(), p.y()) - 0.05) return false;
    s += step;
  }
  return true;
}

}  // namespace diastereo::synth
