// The match-based part of the rectification: vertical-residual gate, robust translation t,
// vertical correction s, disparity range, and the altitude-range fallback.

#include "diastereo/rectify/rectify.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "internal.hpp"

namespace diastereo::rectify {
namespace {

using detail::quantile;
using detail::residual_stats;

struct Gated {
  std::vector<double> disparity, vertical;
};

// Drops matches whose vertical residual is far from the median: they are wrong, whatever
// their disparity, and a wrong disparity would bias the translation.
Gated gate_matches(const match::Matches& matches, double gate_px) {
  std::vector<double> vertical;
  for (const match::Match& m : matches) vertical.push_back(m.left.y - m.right.y);
  const double median = quantile(vertical, 0.5);
  Gated g;
  for (const match::Match& m : matches) {
    const double v = m.left.y - m.right.y;
    if (std::abs(v - median) > gate_px || !std::isfinite(v)) continue;
    g.disparity.push_back(m.left.x - m.right.x);
    g.vertical.push_back(v);
  }
  return g;
}

void apply_altitude_fallback(const PairInputs& pair, const RectifyOptions& opt, Rectification& r,
                             int usable) {
  const auto [lo, hi] = altitude_disparity_range(pair, r, r.h_min, r.h_max);
  r.translation_t = lo - opt.margin_px;
  r.vertical_s = 0;
  r.h_right = Homography::translation(r.translation_t, 0) * r.h_right;
  r.d_min = opt.margin_px;
  r.d_max = hi - r.translation_t;
  r.range_source = opt.h_min && opt.h_max ? "given" : "rpc";
  r.fallback = cat("only ", usable, " usable matches (fewer than ", opt.min_matches,
                   "): disparity range from the altitude range [", r.h_min, ", ", r.h_max,
                   "] m through the RPCs, no vertical correction");
}

}  // namespace

namespace detail {

// The canvas grown by ⌈d_max⌉ columns on the left, both images shifted alike (the disparities
// stay): the right pixel (u − d, v) of every ROI pixel then lies inside the canvas.
Rectification extended_left(Rectification r) {
  const int extra = static_cast<int>(std::ceil(std::max(0.0, r.d_max)));
  const Homography shift = Homography::translation(extra, 0);
  r.h_left = shift * r.h_left;
  r.h_right = shift * r.h_right;
  r.width += extra;
  return r;
}

}  // namespace detail

Rectification rectify_pair(const PairInputs& pair, const RectifyOptions& opt,
                           const PreliminaryWarp& warp_preliminary, const RectifiedMatcher& matcher,
                           const Execution& execution) {
  Progress& progress = execution.progress_sink();
  Rectification r = rpc_rectification(pair, opt);
  progress.update(0.1, "preliminary warp");
  const auto [left, right] = warp_preliminary(r);
  progress.update(0.4, "matching");
  const match::Matches matches = matcher(left, right);
  progress.update(0.9, "registration");
  r.matches_found = static_cast<int>(matches.size());
  const Gated g = gate_matches(matches, opt.vertical_gate_px);
  r.matches_used = static_cast<int>(g.disparity.size());
  r.range_source = "matches";
  r.range_matches = r.matches_used;
  if (r.matches_used < opt.min_matches) {
    apply_altitude_fallback(pair, opt, r, r.matches_used);
    progress.update(1.0);
    return opt.extend_left ? detail::extended_left(r) : r;
  }
  r.before = residual_stats(g.vertical);
  r.translation_t = quantile(g.disparity, opt.quantile) - opt.margin_px;
  r.vertical_s = r.before.median;
  r.h_right = Homography::translation(r.translation_t, r.vertical_s) * r.h_right;
  std::vector<double> after, disparity;
  for (double v : g.vertical) after.push_back(v - r.vertical_s);
  for (double d : g.disparity) disparity.push_back(d - r.translation_t);
  r.after = residual_stats(after);
  const double lo = quantile(disparity, opt.quantile), hi = quantile(disparity, 1.0 - opt.quantile);
  const double widen = std::max(10.0, opt.range_margin * (hi - lo));
  r.d_min = std::max(0.0, lo - widen);
  r.d_max = hi + widen;
  if (opt.h_min && opt.h_max) {  // a known altitude range bounds what sparse matches miss
    const auto [alt_lo, alt_hi] = altitude_disparity_range(pair, r, r.h_min, r.h_max);
    r.d_min = std::max(0.0, std::min(r.d_min, alt_lo));
    r.d_max = std::max(r.d_max, alt_hi);
  }
  progress.update(1.0);
  return opt.extend_left ? detail::extended_left(r) : r;
}

}  // namespace diastereo::rectify
