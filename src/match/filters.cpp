#include "diastereo/match/filters.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo::match {
namespace {

std::vector<cv::Point2d> left_points(const Matches& matches) {
  std::vector<cv::Point2d> out;
  out.reserve(matches.size());
  for (const Match& m : matches) out.emplace_back(m.left.x, m.left.y);
  return out;
}

std::vector<cv::Point2d> right_points(const Matches& matches) {
  std::vector<cv::Point2d> out;
  out.reserve(matches.size());
  for (const Match& m : matches) out.emplace_back(m.right.x, m.right.y);
  return out;
}

// Bounding box of points, as pixel-centre coordinates.
struct Bounds {
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  double x_max = -x_min, y_max = -x_min;
  bool valid = true;
  void add(const Point2& p) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      valid = false;
      return;
    }
    x_min = std::min(x_min, p.x), x_max = std::max(x_max, p.x);
    y_min = std::min(y_min, p.y), y_max = std::max(y_max, p.y);
  }
};

// Where the border of `window` (of image `from`) lands in image `to`, over both heights: a
// 5 × 5 grid along the border follows the slight curvature of the RPC mapping.
Bounds map_border(const rpc::RpcModel& from, const rpc::RpcModel& to, const Window& window,
                  double h_min, double h_max) {
  Bounds b;
  const Box area = pixel_area(window);
  constexpr int kSteps = 4;
  for (double h : {h_min, h_max})
    for (int j = 0; j <= kSteps; ++j)
      for (int i = 0; i <= kSteps; ++i) {
        if (i != 0 && i != kSteps && j != 0 && j != kSteps) continue;
        const Point2 p{area.x + area.width * i / kSteps, area.y + area.height * j / kSteps};
        const rpc::Localization g = rpc::localize(from, p, h);
        if (!g.converged) {
          b.valid = false;
          return b;
        }
        b.add(rpc::project(to, {g.lon, g.lat, h}));
      }
  return b;
}

// The pixels whose centres lie in the bounds widened by `margin`, clipped to `limits`.
Window window_of(const Bounds& b, int margin, const Window& limits) {
  const double lo_x = std::max<double>(limits.x, std::floor(b.x_min) - margin);
  const double lo_y = std::max<double>(limits.y, std::floor(b.y_min) - margin);
  const double hi_x = std::min<double>(limits.x + limits.width - 1, std::ceil(b.x_max) + margin);
  const double hi_y = std::min<double>(limits.y + limits.height - 1, std::ceil(b.y_max) + margin);
  if (!b.valid || hi_x < lo_x || hi_y < lo_y) return {};
  return {static_cast<int>(lo_x), static_cast<int>(lo_y), static_cast<int>(hi_x - lo_x) + 1,
          static_cast<int>(hi_y - lo_y) + 1};
}

}  // namespace

Matches keep_fundamental_inliers(const Matches& matches, const RansacOptions& options,
                                 RansacReport* report) {
  RansacReport local;
  RansacReport& r = report ? *report : local;
  r = {};
  if (!(options.threshold_px > 0))
    throw_usage_error("RANSAC threshold must be > 0 px, got ", options.threshold_px);
  if (matches.size() < std::max<std::size_t>(options.min_matches, 8)) {
    r.note = cat("skipped: ", matches.size(), " matches, fewer than ",
                 std::max<std::size_t>(options.min_matches, 8), "; all kept");
    return matches;
  }
  std::vector<std::uint8_t> inlier;
  cv::Mat f;
  try {
    cv::setRNGSeed(options.seed);
    f = cv::findFundamentalMat(left_points(matches), right_points(matches), cv::FM_RANSAC,
                               options.threshold_px, options.confidence, options.max_iterations,
                               inlier);
  } catch (const cv::Exception& e) {
    throw_runtime_error("OpenCV findFundamentalMat failed on ", matches.size(),
                        " matches: ", e.what());
  }
  r.applied = true;
  if (f.empty() || inlier.size() != matches.size()) {
    r.note = "no fundamental matrix found: no match kept";
    return {};
  }
  Matches out;
  for (std::size_t i = 0; i < matches.size(); ++i)
    if (inlier[i]) out.push_back(matches[i]);
  return out;
}

Matches keep_within_epipolar_band(const Matches& matches, const AffineFundamental& f,
                                  double band_px) {
  if (!(band_px > 0)) throw_usage_error("epipolar band must be > 0 px, got ", band_px);
  Matches out;
  for (const Match& m : matches)
    if (epipolar_distance(f, m) < band_px) out.push_back(m);
  return out;
}

AffineFundamental rpc_affine_fundamental(const rpc::RpcModel& left, const rpc::RpcModel& right,
                                         const Box& region, double h_min, double h_max, int n) {
  return fit_affine_fundamental(rpc_virtual_matches(left, right, region, h_min, h_max, n));
}

Box pixel_area(const Window& window) {
  return {window.x - 0.5, window.y - 0.5, static_cast<double>(window.width),
          static_cast<double>(window.height)};
}

Window left_overlap(const rpc::RpcModel& left, const rpc::RpcModel& right,
                    const Window& left_window, const Window& right_window, double h_min,
                    double h_max) {
  return window_of(map_border(right, left, right_window, h_min, h_max), 0, left_window);
}

Window right_window_for(const rpc::RpcModel& left, const rpc::RpcModel& right, const Window& roi,
                        double h_min, double h_max, std::array<int, 2> right_size, int margin_px) {
  const Window right_image{0, 0, right_size[0], right_size[1]};
  const Window w = window_of(map_border(left, right, roi, h_min, h_max), margin_px, right_image);
  if (w.empty())
    throw_input_error("the RPCs map the left ROI (x ", roi.x, ", y ", roi.y, ", ", roi.width, " x ",
                      roi.height, ") outside the right image (", right_size[0], " x ",
                      right_size[1], ") at heights ", h_min, " .. ", h_max, " m");
  return w;
}

}  // namespace diastereo::match
