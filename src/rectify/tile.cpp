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

bool inside(const Box& b, const Point2& p) {
  return p.x >= b.x && p.y >= b.y && p.x <= b.x + b.width && p.y <= b.y + b.height;
}

Box grown(const Box& b, double px) {
  return {b.x - px, b.y - px, b.width + 2 * px, b.height + 2 * px};
}

bool covers(const Box& outer, const Box& inner) {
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
Neighbourhood neighbourhood(const PairSurvey& s, const Box& roi, double context, int min_matches) {
  Neighbourhood n;
  for (n.context_px = std::max(context, 16.0);; n.context_px *= 2) {
    const Box box = grown(roi, n.context_px);
    n.matches.clear();
    for (const SurveyMatch& m : s.matches)
      if (inside(box, m.left)) n.matches.push_back(&m);
    if (int(n.matches.size()) >= min_matches || covers(box, s.region) || n.context_px > 1e7)
      return n;
  }
}

std::array<double, 2> with_given(std::array<double, 2> r, const RectifyOptions& opt) {
  if (!opt.h_min || !opt.h_max) return r;
  return {std::min(r[0], *opt.h_min), std::max(r[1], *opt.h_max)};
}

// The neighbourhood's heights with margin, within the pair's range, and the given range with it.
std::array<double, 2> local_range(const Neighbourhood& n, const PairSurvey& s, double q,
                                  const RectifyOptions& opt, const TileRangeOptions& o) {
  std::vector<double> h;
  for (const SurveyMatch* m : n.matches) h.push_back(m->h);
  const double lo = quantile(h, q), hi = quantile(h, 1 - q);
  const double margin = std::max(o.margin_m, o.margin_share * (hi - lo));
  const double a = std::max(lo - margin, s.altitude_range[0]);
  const double b = std::min(hi + margin, s.altitude_range[1]);
  if (b - a >= 1) return with_given({a, b}, opt);
  return s.altitude_range;  // the tile's matches lie outside the pair's range: trust the pair's
}

}  // namespace

std::array<double, 2> retry_altitude_range(const PairSurvey& s, const RectifyOptions& opt,
                                           const TileRangeOptions& o) {
  if (s.range_source != "matches") return s.altitude_range;
  const double span = s.altitude_range[1] - s.altitude_range[0];
  const double margin = std::max(o.retry_margin_m, o.retry_margin_share * span);
  return with_given({s.altitude_range[0] - margin, s.altitude_range[1] + margin}, opt);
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

// The RMS of vL − vR of virtual matches over the tile under r's homographies: the affine error
// of r's canvas there.
double canvas_error_px(const PairInputs& pair, const Rectification& r, int grid) {
  const match::Matches v =
      match::rpc_virtual_matches(pair.left_rpc, pair.right_rpc, r.roi, r.h_min, r.h_max, grid);
  double sum = 0;
  for (const match::Match& m : v) {
    const double dv = r.h_left.apply(m.left).y - r.h_right.apply(m.right).y;
    sum += dv * dv;
  }
  return v.empty() ? 1e9 : std::sqrt(sum / double(v.size()));
}

// The tile as an integer window of the pair's canvas, when that canvas is exact enough here:
// the same resampling grid in every tile, whatever the tiling.
bool use_pair_canvas(Rectification& r, const PairInputs& pair, const PairSurvey& s,
                     const RectifyOptions& opt, double max_error_px) {
  if (s.canvas_width <= 0) return false;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Point2& c : {Point2{r.roi.x, r.roi.y}, Point2{r.roi.x + r.roi.width, r.roi.y},
                          Point2{r.roi.x, r.roi.y + r.roi.height},
                          Point2{r.roi.x + r.roi.width, r.roi.y + r.roi.height}}) {
    const Point2 p = s.canvas_left.apply(c);
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  Rectification w = r;
  const double ox = std::floor(x0), oy = std::floor(y0);
  const Homography window = Homography::translation(-ox, -oy);
  w.h_left = window * s.canvas_left;
  w.h_right = window * s.canvas_right;
  w.width = static_cast<int>(std::ceil(x1 - ox));
  w.height = static_cast<int>(std::ceil(y1 - oy));
  w.flipped = s.canvas_flipped;
  const double error = canvas_error_px(pair, w, opt.virtual_grid);
  if (error > max_error_px) return false;
  w.rpc_epipolar_rms_px = error;
  r = w;
  return true;
}

// Every match of the survey: the neighbourhood of a tile that is a window of the survey's
// canvas, for its vertical correction.
Neighbourhood whole_survey(const PairSurvey& s) {
  Neighbourhood n;
  for (const SurveyMatch& m : s.matches) n.matches.push_back(&m);
  n.context_px = std::max(s.region.width, s.region.height);
  return n;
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
    heights = local_range(near, survey, opt.quantile, opt, range);
    source = "tile matches";
  } else if (usable) {
    heights = retry_altitude_range(survey, opt, range);
    source = "pair range";
  }
  RectifyOptions geometry = opt;
  geometry.h_min = heights[0];
  geometry.h_max = heights[1];
  Rectification r = rpc_rectification(pair, geometry);
  const bool on_canvas = use_pair_canvas(r, pair, survey, geometry, range.max_canvas_error_px);
  r.range_source = source;
  r.range_matches = static_cast<int>(near.matches.size());
  r.range_context_px = near.context_px;
  // On the pair's canvas, one vertical correction for the whole canvas, from all its matches:
  // the canvas is one rectification, so its pointing correction is one too, and a tile then
  // gets the same correction whatever the tiling or the ROI that made it (docs/design/
  // pair-survey.md). A tile off the canvas has its own rectification and its own correction.
  if (usable)
    vertical_correction(r, pair,
                        on_canvas && mode == TileRange::Local ? whole_survey(survey) : near,
                        opt.vertical_gate_px * survey.overview_factor);
  else
    r.fallback = survey.warning;
  // 2 px beyond the range's corners: the affine canvas is exact only to the sub-pixel.
  const auto [lo, hi] = altitude_disparity_range(pair, r, heights[0], heights[1]);
  // A whole-pixel t: tiles that share the pair's canvas then share its right-image grid too.
  r.translation_t = std::floor(lo - 2 - opt.margin_px);
  r.h_right = Homography::translation(r.translation_t, r.vertical_s) * r.h_right;
  r.d_min = opt.margin_px;
  r.d_max = hi + 2 - r.translation_t;
  return opt.extend_left ? detail::extended_left(r) : r;
}

}  // namespace diastereo::rectify
