// A tile's rectification from the pair survey: its matches in and around the tile give the
// vertical correction and the altitude range, the RPCs turn the range into disparities.

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/rectify/survey.hpp"
#include "internal.hpp"

namespace diastereo::rectify {
namespace {

using detail::quantile;
using detail::residual_stats;

bool inside(const match::Box& b, const Point2& p) {
  return p.x >= b.x && p.y >= b.y && p.x <= b.x + b.width && p.y <= b.y + b.height;
}

match::Box grown(const match::Box& b, double px) {
  return {b.x - px, b.y - px, b.width + 2 * px, b.height + 2 * px};
}

bool covers(const match::Box& outer, const match::Box& inner) {
  return outer.x <= inner.x && outer.y <= inner.y &&
         outer.x + outer.width >= inner.x + inner.width &&
         outer.y + outer.height >= inner.y + inner.height;
}

struct Neighbourhood {
  std::vector<const SurveyMatch*> matches;
  double context_px = 0;
};

// The survey's matches within the tile grown by the context, the context doubled until they
// are enough or it covers the whole surveyed region.
Neighbourhood neighbourhood(const PairSurvey& s, const match::Box& roi, double context,
                            int min_matches) {
  Neighbourhood n;
  for (n.context_px = context;; n.context_px *= 2) {
    const match::Box box = grown(roi, n.context_px);
    n.matches.clear();
    for (const SurveyMatch& m : s.matches)
      if (inside(box, m.left)) n.matches.push_back(&m);
    if (int(n.matches.size()) >= min_matches || covers(box, s.region) || n.context_px > 1e7)
      return n;
  }
}

std::array<double, 2> local_range(const Neighbourhood& n, const PairSurvey& s, double q,
                                  const TileRangeOptions& o) {
  std::vector<double> h;
  for (const SurveyMatch* m : n.matches) h.push_back(m->h);
  const double lo = quantile(h, q), hi = quantile(h, 1 - q);
  const double margin = std::max(o.margin_m, o.margin_share * (hi - lo));
  const double a = std::max(lo - margin, s.altitude_range[0]);
  const double b = std::min(hi + margin, s.altitude_range[1]);
  if (b - a >= 1) return {a, b};
  return s.altitude_range;  // the tile's matches lie outside the pair's range: trust the pair's
}

}  // namespace

std::array<double, 2> retry_altitude_range(const PairSurvey& s, const RectifyOptions& opt,
                                           const TileRangeOptions& o) {
  if (s.range_source != "matches") return s.altitude_range;
  const double span = s.altitude_range[1] - s.altitude_range[0];
  const double margin = std::max(o.retry_margin_m, o.retry_margin_share * span);
  double lo = s.altitude_range[0] - margin, hi = s.altitude_range[1] + margin;
  if (opt.h_min && opt.h_max) lo = std::max(lo, *opt.h_min), hi = std::min(hi, *opt.h_max);
  return {lo, hi};
}

namespace {

// s = the median, over the neighbourhood's matches, of how far the pointing error moves each
// one across the rows of the tile's canvas: vR(q̂) − vR(q), q̂ being where the RPCs put the match
// at its height. The canvas's own affine error (vL(p) − vR(q̂)) is left out: it is ~0 inside
// the tile, which the canvas was fitted over, but grows away from it, and a tile with few
// matches of its own takes them from far around.
void vertical_correction(Rectification& r, const PairInputs& pair, const Neighbourhood& n,
                         double gate_px) {
  std::vector<double> vertical;
  for (const SurveyMatch* m : n.matches) {
    const rpc::Localization g = rpc::localize(pair.left_rpc, m->left, m->h);
    if (!g.converged) continue;
    const Point2 predicted = rpc::project(pair.right_rpc, {g.lon, g.lat, m->h});
    vertical.push_back(r.h_right.apply(predicted).y - r.h_right.apply(m->right).y);
  }
  const double median = quantile(vertical, 0.5);
  std::vector<double> kept;
  for (double v : vertical)
    if (std::abs(v - median) <= gate_px) kept.push_back(v);
  r.matches_found = static_cast<int>(n.matches.size());
  r.matches_used = static_cast<int>(kept.size());
  r.before = residual_stats(kept);
  r.vertical_s = r.before.median;
  std::vector<double> after;
  for (double v : kept) after.push_back(v - r.vertical_s);
  r.after = residual_stats(after);
}

}  // namespace

Rectification rectify_tile(const PairInputs& pair, const RectifyOptions& opt,
                           const PairSurvey& survey, TileRange mode,
                           const TileRangeOptions& range) {
  if (!opt.roi) throw_usage_error("rectify_tile needs the tile's ROI");
  const bool usable = survey.usable(opt.min_matches);
  const double context =
      range.context_px > 0 ? range.context_px : std::max(opt.roi->width, opt.roi->height);
  const Neighbourhood near =
      usable ? neighbourhood(survey, *opt.roi, context, opt.min_matches) : Neighbourhood{};
  std::array<double, 2> heights = survey.altitude_range;
  std::string source = survey.range_source;
  if (usable && mode == TileRange::Local) {
    heights = local_range(near, survey, opt.quantile, range);
    source = "tile matches";
  } else if (usable) {
    heights = retry_altitude_range(survey, opt, range);
    source = "pair range";
  }
  RectifyOptions geometry = opt;
  geometry.h_min = heights[0];
  geometry.h_max = heights[1];
  Rectification r = rpc_rectification(pair, geometry);
  r.range_source = source;
  r.range_matches = static_cast<int>(near.matches.size());
  r.range_context_px = near.context_px;
  if (usable) vertical_correction(r, pair, near, opt.vertical_gate_px * survey.overview_factor);
  else r.fallback = survey.warning;
  // 2 px beyond the range's corners: the affine canvas is exact only to the sub-pixel.
  const auto [lo, hi] = altitude_disparity_range(pair, r, heights[0], heights[1]);
  r.translation_t = lo - 2 - opt.margin_px;
  r.h_right = Homography::translation(r.translation_t, r.vertical_s) * r.h_right;
  r.d_min = opt.margin_px;
  r.d_max = hi + 2 - r.translation_t;
  return opt.extend_left ? detail::extended_left(r) : r;
}

}  // namespace diastereo::rectify
