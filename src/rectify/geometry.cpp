// The RPC-only part of the rectification: similarities from the affine F, canvas, shear,
// polarity, and the disparity range an altitude range implies.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "diastereo/core/error.hpp"
#include "diastereo/rectify/rectify.hpp"

namespace diastereo::rectify {
namespace {

using match::AffineFundamental;

std::array<Point2, 4> corners(const Box& b) {
  return {Point2{b.x, b.y},
          {b.x + b.width, b.y},
          {b.x + b.width, b.y + b.height},
          {b.x, b.y + b.height}};
}

// de Franchis et al. 2014, Alg. 1 (docs/design/rectification.md §3.2): y'1 − y'2 is then the
// epipolar constraint divided by √(rs), so rows match on the epipolar manifold.
std::pair<Homography, Homography> rectifying_similarities(const AffineFundamental& f) {
  const double r = std::hypot(f.c, f.d), s = std::hypot(f.a, f.b);
  const double zoom = std::sqrt(r / s), t = 0.5 * f.e / std::sqrt(r * s);
  const Homography s1 = Homography::from_row_major(
      {zoom * f.d / r, -zoom * f.c / r, 0, zoom * f.c / r, zoom * f.d / r, t, 0, 0, 1});
  const Homography s2 = Homography::from_row_major(
      {-f.b / (s * zoom), f.a / (s * zoom), 0, -f.a / (s * zoom), -f.b / (s * zoom), -t, 0, 0, 1});
  return {s1, s2};
}

struct Bounds {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  void add(const Point2& p) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
};

// Ground at z_avg onto near-zero disparity across the ROI: an x-only affine correction of the
// right image fitted on a 4 × 4 grid at that height (s2p register_with_shear).
Homography shear_correction(const PairInputs& pair, const Box& roi, const Homography& hl,
                            const Homography& hr, double z_avg) {
  const match::Matches grid =
      match::rpc_virtual_matches(pair.left_rpc, pair.right_rpc, roi, z_avg, z_avg, 4);
  // The grid comes once per height, and all 4 heights are z_avg: keep the first copy (16).
  const std::size_t unique = grid.size() / 4;
  if (unique < 3)
    throw_input_error("RPC localization failed over the ROI at ", z_avg,
                      " m: no shear can be fitted");
  Eigen::MatrixXd a(static_cast<Eigen::Index>(unique), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(unique));
  for (std::size_t i = 0; i < unique; ++i) {
    const Point2 l = hl.apply(grid[i].left), r = hr.apply(grid[i].right);
    a.row(static_cast<Eigen::Index>(i)) << r.x, r.y, 1.0;
    b(static_cast<Eigen::Index>(i)) = l.x;
  }
  const Eigen::Vector3d abc = a.colPivHouseholderQr().solve(b);
  return Homography::from_row_major({abc(0), abc(1), abc(2), 0, 1, 0, 0, 0, 1});
}

double disparity_at(const PairInputs& pair, const Homography& hl, const Homography& hr,
                    const Point2& left_pixel, double h) {
  const rpc::Localization g = rpc::localize(pair.left_rpc, left_pixel, h);
  if (!g.converged) return std::numeric_limits<double>::quiet_NaN();
  const Point2 l = hl.apply(rpc::project(pair.left_rpc, {g.lon, g.lat, h}));
  const Point2 r = hr.apply(rpc::project(pair.right_rpc, {g.lon, g.lat, h}));
  return l.x - r.x;
}

}  // namespace

Box overlap_roi(const PairInputs& pair, double h) {
  // The left-image box of what the right image sees at the middle height.
  Bounds b;
  const double w = pair.right_size[0], hh = pair.right_size[1];
  for (const Point2 c : {Point2{-0.5, -0.5}, Point2{w - 0.5, -0.5}, Point2{w - 0.5, hh - 0.5},
                         Point2{-0.5, hh - 0.5}, Point2{w / 2, -0.5}, Point2{w / 2, hh - 0.5},
                         Point2{-0.5, hh / 2}, Point2{w - 0.5, hh / 2}}) {
    const rpc::Localization g = rpc::localize(pair.right_rpc, c, h);
    if (!g.converged)
      throw_input_error("right RPC localization of image corner (", c.x, ", ", c.y, ") failed");
    b.add(rpc::project(pair.left_rpc, {g.lon, g.lat, h}));
  }
  return {b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0};
}

namespace {

Box clip_to_left_image(const Box& roi, const PairInputs& pair, bool user_given) {
  const double x0 = std::max(roi.x, -0.5), y0 = std::max(roi.y, -0.5);
  const double x1 = std::min(roi.x + roi.width, pair.left_size[0] - 0.5);
  const double y1 = std::min(roi.y + roi.height, pair.left_size[1] - 0.5);
  if (x1 - x0 < 8 || y1 - y0 < 8) {
    if (user_given)
      throw_input_error("ROI (", roi.x, ", ", roi.y, ", ", roi.width, ", ", roi.height,
                        ") lies outside the left image (", pair.left_size[0], "x",
                        pair.left_size[1], "); give an ROI inside it");
    throw_input_error(
        "the images do not overlap: the right image covers no part of the left one at the "
        "altitudes given (check the RPCs and --alt-range)");
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

// A stereo pair needs the two views to see the ground from different directions: the relative
// image motion of a point between the lowest and highest altitude is the parallax.
void require_parallax(const PairInputs& pair, const Box& roi, double h_min, double h_max) {
  const Point2 centre{roi.x + 0.5 * roi.width, roi.y + 0.5 * roi.height};
  Point2 motion[2];
  for (int side = 0; side < 2; ++side) {
    const rpc::Localization low = rpc::localize(pair.left_rpc, centre, h_min);
    const rpc::Localization high = rpc::localize(pair.left_rpc, centre, h_max);
    if (!low.converged || !high.converged) return;  // later steps report localization failures
    const rpc::RpcModel& m = side == 0 ? pair.left_rpc : pair.right_rpc;
    const Point2 a = rpc::project(m, {low.lon, low.lat, h_min}),
                 b = rpc::project(m, {high.lon, high.lat, h_max});
    motion[side] = {b.x - a.x, b.y - a.y};
  }
  if (std::hypot(motion[1].x - motion[0].x, motion[1].y - motion[0].y) < 0.01)
    throw_input_error("the two images see the ground from the same direction (no parallax between ",
                      h_min, " and ", h_max,
                      " m): identical images or RPCs? A stereo pair needs two different views");
}

}  // namespace

Rectification rpc_rectification(const PairInputs& pair, const RectifyOptions& opt) {
  Rectification r;
  const rpc::RpcModel& left = pair.left_rpc;
  r.h_min = opt.h_min.value_or(left.alt_offset - std::abs(left.alt_scale));
  r.h_max = opt.h_max.value_or(left.alt_offset + std::abs(left.alt_scale));
  if (!(r.h_max > r.h_min))
    throw_usage_error("altitude range [", r.h_min, ", ", r.h_max, "] must have min < max");
  const double z_avg = 0.5 * (r.h_min + r.h_max);

  Box roi = opt.roi ? *opt.roi : overlap_roi(pair, z_avg);
  roi = {roi.x - opt.roi_margin_px, roi.y - opt.roi_margin_px, roi.width + 2 * opt.roi_margin_px,
         roi.height + 2 * opt.roi_margin_px};
  r.roi = clip_to_left_image(roi, pair, opt.roi.has_value());

  require_parallax(pair, r.roi, r.h_min, r.h_max);
  const match::Matches virtual_matches =
      match::rpc_virtual_matches(left, pair.right_rpc, r.roi, r.h_min, r.h_max, opt.virtual_grid);
  if (virtual_matches.size() < 8)
    throw_input_error("only ", virtual_matches.size(),
                      " virtual RPC matches could be built over the ROI");
  r.fundamental = match::fit_affine_fundamental(virtual_matches);
  auto [s1, s2] = rectifying_similarities(r.fundamental);

  Bounds b;
  for (const Point2& c : corners(r.roi)) b.add(s1.apply(c));
  const Homography origin = Homography::translation(-b.x0, -b.y0);
  r.h_left = origin * s1;
  r.h_right = origin * s2;
  r.width = static_cast<int>(std::lround(b.x1 - b.x0));
  r.height = static_cast<int>(std::lround(b.y1 - b.y0));

  r.h_right = shear_correction(pair, r.roi, r.h_left, r.h_right, z_avg) * r.h_right;

  const Point2 centre{r.roi.x + 0.5 * r.roi.width, r.roi.y + 0.5 * r.roi.height};
  const double d_low = disparity_at(pair, r.h_left, r.h_right, centre, z_avg);
  const double d_high =
      disparity_at(pair, r.h_left, r.h_right, centre, z_avg + opt.polarity_probe_m);
  if (!std::isfinite(d_low) || !std::isfinite(d_high))
    throw_input_error(
        "RPC localization failed at the ROI centre: cannot test the disparity polarity");
  if (d_high == d_low)
    throw_input_error(
        "disparity does not change with altitude: the two views see the ground from the same "
        "direction (identical images or RPCs?), so no heights can be triangulated");
  if (d_high < d_low) {
    const Homography mirror = Homography::from_row_major({-1, 0, r.width - 1.0, 0, 1, 0, 0, 0, 1});
    r.h_left = mirror * r.h_left;
    r.h_right = mirror * r.h_right;
    r.flipped = true;
  }

  double sum = 0;
  for (const match::Match& m : virtual_matches) {
    const double dv = r.h_left.apply(m.left).y - r.h_right.apply(m.right).y;
    sum += dv * dv;
  }
  r.rpc_epipolar_rms_px = std::sqrt(sum / virtual_matches.size());
  std::tie(r.d_min, r.d_max) = altitude_disparity_range(pair, r, r.h_min, r.h_max);
  return r;
}

std::pair<double, double> altitude_disparity_range(const PairInputs& pair, const Rectification& r,
                                                   double h_min, double h_max) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 2; ++i) {
      const Point2 p{r.roi.x + r.roi.width * i / 2.0, r.roi.y + r.roi.height * j / 2.0};
      for (double h : {h_min, h_max}) {
        const double d = disparity_at(pair, r.h_left, r.h_right, p, h);
        if (!std::isfinite(d)) continue;
        lo = std::min(lo, d), hi = std::max(hi, d);
      }
    }
  if (!(hi >= lo))
    throw_input_error("RPC localization failed over the whole ROI: no disparity range");
  return {lo, hi};
}

}  // namespace diastereo::rectify
