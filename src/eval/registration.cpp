#include "diastereo/eval/registration.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo::eval {

namespace {

int floor_div2(int v) {
  return v >= 0 ? v / 2 : -((-v + 1) / 2);
}

struct LevelResult {
  int dx = 0, dy = 0;
  double ncc = NAN;
  bool on_edge = false;
};

// Scan order and ties as compute_ncc: dy outer, dx inner, the first strict maximum wins.
LevelResult search_level(const ImageF& gt, const ImageF& pred, int cx, int cy, int radius) {
  const int side = 2 * radius + 1;
  std::vector<double> scores(static_cast<std::size_t>(side) * side);
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < side * side; ++k)
    scores[k] = shifted_ncc(gt, pred, cx - radius + k % side, cy - radius + k / side);
  LevelResult best{cx, cy, NAN, false};
  for (int k = 0; k < side * side; ++k) {
    if (std::isnan(scores[k]) || !(std::isnan(best.ncc) || scores[k] > best.ncc)) continue;
    best.ncc = scores[k];
    best.dx = cx - radius + k % side, best.dy = cy - radius + k / side;
  }
  best.on_edge = !std::isnan(best.ncc) &&
                 (std::abs(best.dx - cx) == radius || std::abs(best.dy - cy) == radius);
  return best;
}

LevelResult recursive_ncc(const ImageF& gt, const ImageF& pred, int init_dx, int init_dy,
                          const RegistrationOptions& o, int& levels, int& reach) {
  int cx = init_dx, cy = init_dy;
  if (std::min(gt.width(), gt.height()) > o.min_side) {
    const LevelResult coarse =
        recursive_ncc(downsample2x(gt, o.paper_downsample), downsample2x(pred, o.paper_downsample),
                      floor_div2(init_dx), floor_div2(init_dy), o, levels, reach);
    cx = 2 * coarse.dx, cy = 2 * coarse.dy;
    ++levels;
    reach = 2 * reach + o.radius;
  } else {
    levels = 1, reach = o.radius;
  }
  return search_level(gt, pred, cx, cy, o.radius);
}

}  // namespace

double shifted_ncc(const ImageF& gt, const ImageF& pred, int dx, int dy) {
  // Sums about fixed origins (the first finite values) to keep the variances exact in double.
  double n = 0, su = 0, sv = 0, suu = 0, svv = 0, suv = 0;
  const int x0 = std::max(0, -dx), x1 = std::min(gt.width(), pred.width() - dx);
  const int y0 = std::max(0, -dy), y1 = std::min(gt.height(), pred.height() - dy);
  double ou = NAN, ov = NAN;
  for (int y = y0; y < y1; ++y) {
    const float* u = gt.band_data(0) + static_cast<std::size_t>(y) * gt.width();
    const float* v = pred.band_data(0) + static_cast<std::size_t>(y + dy) * pred.width() + dx;
    for (int x = x0; x < x1; ++x) {
      if (!std::isfinite(u[x]) || !std::isfinite(v[x])) continue;
      if (std::isnan(ou)) ou = u[x], ov = v[x];
      const double a = u[x] - ou, b = v[x] - ov;
      n += 1, su += a, sv += b, suu += a * a, svv += b * b, suv += a * b;
    }
  }
  if (n < 2) return NAN;
  const double var_u = suu - su * su / n, var_v = svv - sv * sv / n;
  if (!(var_u > 0) || !(var_v > 0)) return NAN;
  return (suv - su * sv / n) / std::sqrt(var_u * var_v);
}

ImageF downsample2x(const ImageF& image, bool paper_quirk) {
  const int w = image.width(), h = image.height();
  ImageF out((w + 1) / 2, (h + 1) / 2, 1, NAN);
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      const int bx = paper_quirk ? std::min(2 * x + 1, w - 1) : 2 * x;
      const int by = paper_quirk ? std::min(2 * y + 1, h - 1) : 2 * y;
      double sum = 0;
      int count = 0;
      for (int j = by; j < std::min(by + 2, h); ++j)
        for (int i = bx; i < std::min(bx + 2, w); ++i)
          if (std::isfinite(image(i, j))) sum += image(i, j), ++count;
      if (count) out(x, y) = static_cast<float>(sum / count);
    }
  return out;
}

Registration register_dsm(const ImageF& gt, const ImageF& pred, const RegistrationOptions& o) {
  if (gt.width() != pred.width() || gt.height() != pred.height())
    throw_runtime_error("register_dsm: the GT is ", gt.width(), "x", gt.height(),
                        " but the prediction is ", pred.width(), "x", pred.height());
  if (o.radius < 0 || o.min_side < 1)
    throw_usage_error("registration radius must be >= 0 and min side >= 1");
  Registration r;
  const LevelResult best = recursive_ncc(gt, pred, 0, 0, o, r.levels, r.reach);
  r.dx = best.dx, r.dy = best.dy, r.ncc = best.ncc;
  r.beyond_search_range = best.on_edge && o.radius > 0;
  double sum = 0;
  long n = 0;
  const ImageF shifted = apply_registration(pred, r);
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (std::isfinite(gt.data()[i]) && std::isfinite(shifted.data()[i]))
      sum += double(gt.data()[i]) - shifted.data()[i], ++n;
  r.dz = n ? sum / n : 0.0;
  return r;
}

ImageF apply_registration(const ImageF& pred, const Registration& reg) {
  ImageF out(pred.width(), pred.height(), 1, NAN);
  for (int y = 0; y < pred.height(); ++y) {
    const int sy = y + reg.dy;
    if (sy < 0 || sy >= pred.height()) continue;
    for (int x = 0; x < pred.width(); ++x) {
      const int sx = x + reg.dx;
      if (sx < 0 || sx >= pred.width()) continue;
      out(x, y) = static_cast<float>(pred(sx, sy) + reg.dz);
    }
  }
  return out;
}

}  // namespace diastereo::eval
