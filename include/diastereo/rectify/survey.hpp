#pragma once
// The pair survey (docs/design/pair-survey.md): one sparse matching pass over a pair's whole
// region, on a downsampled overview when the region is large, done once per pair before any
// tile. Each match is triangulated through the RPCs, so the survey knows the pair's heights:
// it yields the pair's robust altitude range, and every tile then takes its own range, its
// translation and its vertical (pointing) correction from the survey's matches in and around
// it, with no matching of its own. A tile of 300 px with a dozen matches, or none, gets the
// range of its neighbourhood instead of falling back to the RPC's ±alt_scale (a 1 400-px range
// on Pléiades), and a tile whose few matches miss its tall parts is widened by its neighbours'.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/dem_range.hpp"
#include "diastereo/rectify/rectify.hpp"

namespace diastereo::rectify {

inline constexpr const char* kSurveyKind = "survey";

// When a survey match's height counts: another match, a distinct feature (at least
// `distinct_px` away: SIFT's twin keypoints at one spot are one feature) within `radius_px` in
// the left image, lies within tolerance_px + slope · distance of parallax of it (full-res px;
// the distances scaled by the overview factor). The slope term lets sparse matches on steep
// terrain support each other (0.1 px per px is ~20° on Pléiades).
struct HeightSupport {
  double radius_px = 512;
  double tolerance_px = 2;
  double slope = 0.1;
  double distinct_px = 3;
};

struct SurveyOptions {
  std::optional<Box> region;           // left-image region; default what the right image sees
  std::optional<double> h_min, h_max;  // a given altitude range: every range covers it
  // Larger canvases are matched downsampled, by at most max_overview_factor: beyond it the
  // matches would be too coarse for the vertical correction (a 40 000-px image is matched on
  // a 5 000-px overview, not a 1 000-px one).
  double max_overview_pixels = 1e6;
  int max_overview_factor = 8;
  double vertical_gate_px = 2;  // |residual − median| above this (full-res px): dropped
  int min_matches = 20;         // fewer usable matches: the given or RPC range, loudly
  double quantile = 0.005;      // of the heights, each side
  double margin_m = 20;         // the range widened by max(margin_m, margin_share·span)
  double margin_share = 0.2;
  HeightSupport support;
};

// A match in full-image pixels, triangulated: `h` its height, `residual_px` its signed distance
// (right-image px) across the epipolar curve of `left`: the pair's pointing error, plus noise.
struct SurveyMatch {
  Point2 left, right;
  double h = 0, residual_px = 0;
  double m_per_px = 0;  // height change per pixel of parallax at this match
};

// The matches whose height another match supports (HeightSupport), in their order; `scale`
// multiplies the support's pixel distances (the overview factor).
std::vector<SurveyMatch> keep_height_supported(const std::vector<SurveyMatch>& matches,
                                               const HeightSupport& support, double scale = 1);

struct PairSurvey {
  Box region;               // the left-image region surveyed
  int overview_factor = 1;  // the matching canvas was downsampled by this
  std::string matcher;
  int matches_found = 0;                // by the matcher
  std::vector<SurveyMatch> matches;     // those kept (triangulated, within the gate)
  double residual_median_px = 0;        // the pair's pointing error across the epipolar curves
  std::array<double, 2> heights{0, 0};  // the kept matches' height quantiles
  std::array<double, 2> altitude_range{0, 0};  // what bounds every tile of the pair
  // "matches" (heights of the matches, with margin), or "given" / "rpc" when too few matches
  // were usable and the given range or the RPC's alt_offset ± alt_scale stands in.
  std::string range_source;
  std::string warning;  // non-empty when the range is not from matches, or contradicts a given one
  nlohmann::json match_stats = nlohmann::json::object();
  double seconds = 0;
  // The pair's canvas: the RPC rectification of the whole region at the survey's altitude
  // range. Tiles are windows of it wherever its affine approximation holds, so that every
  // tile resamples the images on the same grid and tilings agree (docs/design/pair-survey.md).
  Homography canvas_left, canvas_right;
  int canvas_width = 0, canvas_height = 0;
  bool canvas_flipped = false;
  // With a reference DEM: the kept matches' heights against it (dem_range.hpp).
  std::optional<DemCheck> dem_check;
  bool usable(int min_matches) const { return int(matches.size()) >= min_matches; }
};

// Warps source image `image` (0 left, 1 right) onto a width × height canvas through `h`.
using CanvasWarp = std::function<ImageF(int image, const Homography& h, int width, int height)>;

// Surveys the pair. The right overview is wider than the left by the altitude range's
// disparity span, so that the right image's view of every left pixel lies on it whatever the
// height (a canvas of the left's size shows other ground when the range is the RPC's ±alt_scale
// and the scene is far from its middle); matches are mapped back to full images.
PairSurvey survey_pair(const PairInputs& pair, const SurveyOptions& options, const CanvasWarp& warp,
                       const RectifiedMatcher& matcher, const Execution& execution = {});

// The survey's region grown by `context_px` on every side, clipped to the left image: the
// window a lone ROI is surveyed over, so that its range sees beyond its own borders.
Box grown_region(const Box& roi, double context_px, const PairInputs& pair);

// survey.json: the survey, with a fingerprint of what it was computed from, so that a rerun or
// another Slurm unit reuses it only when that is the same.
void write_survey(const std::filesystem::path& path, const PairSurvey& survey,
                  const std::string& fingerprint, const io::Provenance& provenance);
// The survey in `path` when it exists, is readable and has this fingerprint; else nothing.
std::optional<PairSurvey> read_survey_if_current(const std::filesystem::path& path,
                                                 const std::string& fingerprint);
nlohmann::json to_json(const PairSurvey& survey);
PairSurvey survey_from_json(const nlohmann::json& doc, const std::filesystem::path& file);

// How a tile takes its range from the survey.
enum class TileRange {
  Local,  // the heights of the survey's matches in and around the tile, with margin
  // The retry of a tile that failed its checks: the pair's whole range widened again, and (in
  // run_rpc_rectify) the tile's own full-resolution matching for its vertical correction, in case
  // the survey's matches around it were too few or too coarse.
  Pair,
};

struct TileRangeOptions {
  // A tile is a window of the pair's canvas when the canvas's affine error over the tile (the
  // RMS of its virtual matches' vL − vR) is at most this; else it gets a canvas of its own.
  double max_canvas_error_px = 0.05;
  double context_px = 0;  // matches within the tile grown by this; 0: the tile's larger side
  double margin_m = 20;   // tile range widened by max(margin_m, margin_share · span)
  double margin_share = 0.25;
  double retry_margin_m = 50;  // TileRange::Pair widens the pair range by max(this, share·span)
  double retry_margin_share = 0.5;
};

// The range of a tile's retry: the pair's range widened by max(retry_margin_m,
// retry_margin_share · span), with a given range; the survey's own when it has no matches.
std::array<double, 2> retry_altitude_range(const PairSurvey& survey, const RectifyOptions& options,
                                           const TileRangeOptions& range = {});

// The tile rectification from the survey: RPC geometry over `options.roi`, then the survey's
// matches in and around the tile give the vertical correction s, the altitude range and, from
// it, the disparity range and the translation t. With too few usable matches in the whole pair,
// the survey's (given or RPC) range, and r.fallback says so. A given range (options.h_min/h_max)
// is always covered. The heights' quantile on each side
// is options.quantile.
Rectification rectify_tile(const PairInputs& pair, const RectifyOptions& options,
                           const PairSurvey& survey, TileRange mode,
                           const TileRangeOptions& range = {});

}  // namespace diastereo::rectify
