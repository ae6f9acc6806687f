// The pair survey: overview matching over the pair's region, each match triangulated, gated on
// its distance across the epipolar curve, and the pair's altitude range from the heights.

#include "diastereo/rectify/survey.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/height_solver.hpp"
#include "internal.hpp"

namespace diastereo::rectify {
namespace {

using detail::quantile;
using nlohmann::json;

// The overview: the same rectification, its canvas scaled by 1/f.
Rectification overview_of(const Rectification& r, int f) {
  Rectification o = r;
  const Homography s = Homography::scaling(1.0 / f, 1.0 / f);
  o.h_left = s * r.h_left;
  o.h_right = s * r.h_right;
  o.width = std::max(1, static_cast<int>(std::ceil(double(r.width) / f)));
  o.height = std::max(1, static_cast<int>(std::ceil(double(r.height) / f)));
  return o;
}

// The match triangulated; false when the RPCs cannot place it. The residual is measured across
// the epipolar curve (the height solve leaves nothing along it).
bool triangulate_match(const PairInputs& pair, SurveyMatch& m) {
  const rpc::HeightSolution s =
      rpc::solve_height(pair.left_rpc, pair.right_rpc, m.left, m.right, {pair.left_rpc.alt_offset});
  if (!s.converged || !std::isfinite(s.h)) return false;
  const Point2 at = rpc::project(pair.right_rpc, {s.lon, s.lat, s.h});
  const rpc::Localization up = rpc::localize(pair.left_rpc, m.left, s.h + 10);
  if (!up.converged) return false;
  const Point2 ahead = rpc::project(pair.right_rpc, {up.lon, up.lat, s.h + 10});
  const double tx = ahead.x - at.x, ty = ahead.y - at.y, norm = std::hypot(tx, ty);
  if (!(norm > 0)) return false;
  m.h = s.h;
  m.m_per_px = 10 / norm;
  m.residual_px = ((m.right.x - at.x) * -ty + (m.right.y - at.y) * tx) / norm;
  return std::isfinite(m.residual_px);
}

// The given range and the matches' together (s2p's "wider_sift_exogenous"): the given range is
// what the user knows the scene spans, the matches see what it may miss (a taller roof, a wrong
// number). The matches' own quantiles then need no margin: the given range is the margin.
// When the two do not even meet, a warning says so: one of them is wrong.
std::array<double, 2> with_given(const std::array<double, 2>& heights, double margin,
                                 const SurveyOptions& o, std::string& warning) {
  if (!o.h_min || !o.h_max) return {heights[0] - margin, heights[1] + margin};
  if (heights[1] < *o.h_min || heights[0] > *o.h_max)
    warning = cat("the matches' heights [", heights[0], ", ", heights[1],
                  "] m lie outside the given altitude range [", *o.h_min, ", ", *o.h_max,
                  "] m: check altitude_range or the DEM (both are searched)");
  return {std::min(heights[0], *o.h_min), std::max(heights[1], *o.h_max)};
}

void set_range(PairSurvey& s, const PairInputs& pair, const SurveyOptions& o) {
  if (s.usable(o.min_matches)) {
    std::vector<double> h;
    for (const SurveyMatch& m : s.matches) h.push_back(m.h);
    s.heights = {quantile(h, o.quantile), quantile(h, 1 - o.quantile)};
    const double margin = std::max(o.margin_m, o.margin_share * (s.heights[1] - s.heights[0]));
    s.altitude_range = with_given(s.heights, margin, o, s.warning);
    s.range_source = "matches";
    return;
  }
  const rpc::RpcModel& l = pair.left_rpc;
  const bool given = o.h_min && o.h_max;
  s.altitude_range = given ? std::array{*o.h_min, *o.h_max}
                           : std::array{l.alt_offset - std::abs(l.alt_scale),
                                        l.alt_offset + std::abs(l.alt_scale)};
  s.range_source = given ? "given" : "rpc";
  s.warning = cat(
      "the pair survey kept only ", s.matches.size(), " usable matches (fewer than ", o.min_matches,
      "): every tile takes the ", given ? "given altitude range [" : "RPC's whole altitude range [",
      s.altitude_range[0], ", ", s.altitude_range[1], "] m, without vertical correction",
      given ? "" : "; give \"altitude_range\" or a DEM to narrow it");
}

}  // namespace

// Wrong matches that pass the vertical gate lie on their epipolar line at a random parallax, so
// each has a height of its own, far from any other; a roof or the ground is seen by several
// features close together in the image and in height. Without this filter the range's
// quantiles (near the extremes) follow the few stray heights: tens or hundreds of metres of
// range for nothing, once the matcher's F-RANSAC is loose enough to keep the tall roofs'
// matches (docs/design/dense-accuracy.md, "The survey's range").
std::vector<SurveyMatch> keep_height_supported(const std::vector<SurveyMatch>& matches,
                                               const HeightSupport& support, double scale) {
  std::vector<std::size_t> by_height(matches.size());
  for (std::size_t i = 0; i < matches.size(); ++i) by_height[i] = i;
  std::sort(by_height.begin(), by_height.end(),
            [&](std::size_t a, std::size_t b) { return matches[a].h < matches[b].h; });
  double largest_m_per_px = 0;
  for (const SurveyMatch& m : matches) largest_m_per_px = std::max(largest_m_per_px, m.m_per_px);
  const double radius_px = support.radius_px * scale;
  const auto allowed_px = [&](double apart) {
    return support.tolerance_px * scale + support.slope * apart;
  };
  const double reach_m = allowed_px(radius_px) * largest_m_per_px;
  const auto supports = [&](const SurveyMatch& a, const SurveyMatch& b) {
    const double apart = std::hypot(a.left.x - b.left.x, a.left.y - b.left.y);
    return apart <= radius_px && apart >= support.distinct_px * scale &&
           std::abs(a.h - b.h) <= allowed_px(apart) * std::max(a.m_per_px, b.m_per_px);
  };
  // Heights sorted: only the matches within reach_m of a's height can support it, and the scan
  // stops at the first that does (on a dense ground that is the next match or so).
  const auto has_support = [&](std::size_t k) {
    const SurveyMatch& a = matches[by_height[k]];
    for (std::size_t l = k + 1; l < by_height.size(); ++l) {
      const SurveyMatch& b = matches[by_height[l]];
      if (b.h - a.h > reach_m) break;
      if (supports(a, b)) return true;
    }
    for (std::size_t l = k; l-- > 0;) {
      const SurveyMatch& b = matches[by_height[l]];
      if (a.h - b.h > reach_m) break;
      if (supports(a, b)) return true;
    }
    return false;
  };
  std::vector<char> supported(matches.size(), 0);
  for (std::size_t k = 0; k < by_height.size(); ++k) supported[by_height[k]] = has_support(k);
  std::vector<SurveyMatch> kept;
  for (std::size_t i = 0; i < matches.size(); ++i)
    if (supported[i]) kept.push_back(matches[i]);
  return kept;
}

PairSurvey survey_pair(const PairInputs& pair, const SurveyOptions& o, const CanvasWarp& warp,
                       const RectifiedMatcher& matcher, const Execution& execution) {
  if (!(o.max_overview_pixels >= 1e4))
    throw_usage_error("survey overview must allow at least 10 000 pixels, got ",
                      o.max_overview_pixels);
  if (!(o.vertical_gate_px > 0))
    throw_usage_error("vertical gate must be positive, got ", o.vertical_gate_px);
  const auto t0 = std::chrono::steady_clock::now();
  Progress& progress = execution.progress_sink();
  RectifyOptions geometry;
  // Without a region, the whole left image: what the right one sees depends on the heights,
  // which the survey is there to find (the RPC's middle altitude can be kilometres off).
  geometry.roi =
      o.region ? *o.region : Box{-0.5, -0.5, double(pair.left_size[0]), double(pair.left_size[1])};
  geometry.h_min = o.h_min;
  geometry.h_max = o.h_max;
  const Rectification r = rpc_rectification(pair, geometry);
  PairSurvey s;
  s.region = r.roi;
  const double area = double(r.width) * double(r.height);
  const int wanted = static_cast<int>(std::ceil(std::sqrt(area / o.max_overview_pixels)));
  s.overview_factor = std::clamp(wanted, 1, std::max(1, o.max_overview_factor));
  // The right canvas starts d_max columns further left and spans the range's width more.
  Rectification wide = r;
  wide.h_right = Homography::translation(std::ceil(r.d_max), 0) * r.h_right;
  const int extra = static_cast<int>(std::ceil(r.d_max) - std::floor(r.d_min));
  const Rectification overview = overview_of(wide, s.overview_factor);
  const int right_width = static_cast<int>(std::ceil(double(r.width + extra) / s.overview_factor));
  progress.update(0.05, "survey: overview warp");
  const ImageF left = warp(0, overview.h_left, overview.width, overview.height);
  const ImageF right = warp(1, overview.h_right, right_width, overview.height);
  progress.update(0.3, "survey: matching");
  const match::Matches found = matcher(left, right);
  progress.update(0.8, "survey: triangulating the matches");
  s.matches_found = static_cast<int>(found.size());
  const Homography to_left = overview.h_left.inverse(), to_right = overview.h_right.inverse();
  std::vector<SurveyMatch> placed;
  for (const match::Match& m : found) {
    SurveyMatch sm{to_left.apply(m.left), to_right.apply(m.right)};
    if (triangulate_match(pair, sm)) placed.push_back(sm);
  }
  std::vector<double> residuals;
  for (const SurveyMatch& m : placed) residuals.push_back(m.residual_px);
  s.residual_median_px = quantile(residuals, 0.5);
  // Overview matches are f times less precise: the gate widens with them.
  const double gate = o.vertical_gate_px * s.overview_factor;
  std::vector<SurveyMatch> gated;
  for (const SurveyMatch& m : placed)
    if (std::abs(m.residual_px - s.residual_median_px) <= gate) gated.push_back(m);
  s.matches = keep_height_supported(gated, o.support, s.overview_factor);
  set_range(s, pair, o);
  RectifyOptions at_heights = geometry;
  at_heights.roi = s.region;
  at_heights.h_min = s.altitude_range[0];
  at_heights.h_max = s.altitude_range[1];
  const Rectification canvas = rpc_rectification(pair, at_heights);
  s.canvas_left = canvas.h_left;
  s.canvas_right = canvas.h_right;
  s.canvas_width = canvas.width;
  s.canvas_height = canvas.height;
  s.canvas_flipped = canvas.flipped;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.update(1.0);
  return s;
}

Box grown_region(const Box& roi, double context_px, const PairInputs& pair) {
  const double x0 = std::max(-0.5, roi.x - context_px), y0 = std::max(-0.5, roi.y - context_px);
  const double x1 = std::min(pair.left_size[0] - 0.5, roi.x + roi.width + context_px);
  const double y1 = std::min(pair.left_size[1] - 0.5, roi.y + roi.height + context_px);
  if (x1 <= x0 || y1 <= y0) return roi;  // outside the image: rpc_rectification says so
  return {x0, y0, x1 - x0, y1 - y0};
}

json to_json(const PairSurvey& s) {
  json matches = json::array();
  for (const SurveyMatch& m : s.matches)
    matches.push_back({m.left.x, m.left.y, m.right.x, m.right.y, m.h, m.residual_px});
  return {{"region", {s.region.x, s.region.y, s.region.width, s.region.height}},
          {"overview_factor", s.overview_factor},
          {"matcher", s.matcher},
          {"matches_found", s.matches_found},
          {"matches_kept", s.matches.size()},
          {"residual_median_px", s.residual_median_px},
          {"heights", s.heights},
          {"altitude_range", s.altitude_range},
          {"range_source", s.range_source},
          {"warning", s.warning.empty() ? json(nullptr) : json(s.warning)},
          {"matcher_stats", s.match_stats},
          {"seconds", s.seconds},
          {"canvas",
           {{"H_left", s.canvas_left.row_major()},
            {"H_right", s.canvas_right.row_major()},
            {"size", {s.canvas_width, s.canvas_height}},
            {"flipped", s.canvas_flipped}}},
          {"dem_check", s.dem_check ? to_json(*s.dem_check) : json(nullptr)},
          {"matches_columns", {"left_x", "left_y", "right_x", "right_y", "h", "residual_px"}},
          {"matches", matches}};
}

PairSurvey survey_from_json(const json& doc, const std::filesystem::path& file) {
  PairSurvey s;
  const auto region = io::sidecar_field<std::array<double, 4>>(doc, "/region", file);
  s.region = {region[0], region[1], region[2], region[3]};
  s.overview_factor = io::sidecar_field<int>(doc, "/overview_factor", file);
  s.matcher = io::sidecar_field<std::string>(doc, "/matcher", file);
  s.matches_found = io::sidecar_field<int>(doc, "/matches_found", file);
  s.residual_median_px = io::sidecar_field<double>(doc, "/residual_median_px", file);
  s.heights = io::sidecar_field<std::array<double, 2>>(doc, "/heights", file);
  s.altitude_range = io::sidecar_field<std::array<double, 2>>(doc, "/altitude_range", file);
  if (!(s.altitude_range[1] > s.altitude_range[0]))
    throw_input_error(file.string(), ": field altitude_range must have min < max");
  s.range_source = io::sidecar_field<std::string>(doc, "/range_source", file);
  s.warning = io::sidecar_field_or<std::string>(doc, "/warning", file, "");
  s.match_stats = io::sidecar_field_or<json>(doc, "/matcher_stats", file, json::object());
  s.seconds = io::sidecar_field_or<double>(doc, "/seconds", file, 0.0);
  const auto hl = io::sidecar_field<std::array<double, 9>>(doc, "/canvas/H_left", file);
  const auto hr = io::sidecar_field<std::array<double, 9>>(doc, "/canvas/H_right", file);
  const auto size = io::sidecar_field<std::array<int, 2>>(doc, "/canvas/size", file);
  s.canvas_left = Homography::from_row_major(hl);
  s.canvas_right = Homography::from_row_major(hr);
  s.canvas_width = size[0], s.canvas_height = size[1];
  s.canvas_flipped = io::sidecar_field<bool>(doc, "/canvas/flipped", file);
  if (doc.contains("dem_check") && !doc["dem_check"].is_null())
    s.dem_check = dem_check_from_json(doc["dem_check"], file);
  const auto rows = io::sidecar_field<std::vector<std::array<double, 6>>>(doc, "/matches", file);
  for (const auto& m : rows) {
    for (double v : m)
      if (!std::isfinite(v)) throw_input_error(file.string(), ": field matches holds a non-number");
    s.matches.push_back({{m[0], m[1]}, {m[2], m[3]}, m[4], m[5]});
  }
  return s;
}

void write_survey(const std::filesystem::path& path, const PairSurvey& survey,
                  const std::string& fingerprint, const io::Provenance& provenance) {
  json doc = io::make_sidecar(kSurveyKind, provenance, json::object(), json::object());
  doc["fingerprint"] = fingerprint;
  doc.update(to_json(survey));
  io::write_sidecar(path, doc);
}

std::optional<PairSurvey> read_survey_if_current(const std::filesystem::path& path,
                                                 const std::string& fingerprint) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  try {
    const json doc = io::read_sidecar(path, kSurveyKind);
    if (doc.value("fingerprint", "") != fingerprint) return std::nullopt;
    return survey_from_json(doc, path);
  } catch (const std::exception&) {
    return std::nullopt;  // damaged (not JSON, wrong types): survey again
  }
}

}  // namespace diastereo::rectify
