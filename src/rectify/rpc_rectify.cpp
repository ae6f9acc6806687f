#include "diastereo/rectify/rpc_rectify.hpp"

#include <utility>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rectify/dem_range.hpp"
#include "diastereo/rectify/options.hpp"
#include "diastereo/rectify/warp.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/rpc/summary.hpp"
#include "internal.hpp"

namespace diastereo::rectify {
namespace {

namespace fs = std::filesystem;

rpc::RpcModel load_rpc(const fs::path& image, const fs::path& rpc_file) {
  return rpc::image_rpc(image, rpc_file);
}

// The matchers read band 1; an image of several bands (RGB, RGBN, a stack) would be matched on
// whichever band comes first, silently, so it is refused with the way out.
std::array<int, 2> image_size(const fs::path& path) {
  const io::RasterInfo info = io::raster_info(path);
  if (info.band_count() != 1)
    throw_input_error(path.string(), ": ", info.band_count(),
                      " bands; the stereo chain matches one band (a panchromatic image): "
                      "extract the one to match, e.g. gdal_translate -b 1 ",
                      path.filename().string(), " pan.tif (keeping its RPC metadata)");
  // A blank or constant image (a failed export, a NaN-flooded file) has nothing to match; said
  // here, not as "no valid disparity" tiles later.
  const auto range = io::sampled_value_range(path);
  if (!range)
    throw_input_error(path.string(), ": no pixel with data (all nodata or NaN): nothing to match");
  if ((*range)[0] == (*range)[1])
    throw_input_error(path.string(), ": every pixel is ", (*range)[0],
                      " (a constant image: blank, or a failed export): nothing to match");
  return {info.width, info.height};
}

}  // namespace

// Matches on the preliminary rectified pair: the epipolar lines are rows there. The F-RANSAC
// runs at 1 px, not the matcher's 0.5: fitted to a scene that is mostly ground, its general F
// at 0.5 px took the few matches on tall roofs for outliers, and blind runs never searched those
// roofs. Without it, the wrong matches of diachronic pairs come in clusters (repeated
// patterns) that the survey's height support cannot tell from a roof
// (docs/design/dense-accuracy.md, "The survey's range").
RectifiedMatcher make_rectified_matcher(const RectifyJob& job, match::MatchStats& stats) {
  match::PairMatchOptions m;
  m.features.method = match::feature_method_names().parse(job.matcher);
  m.learned.model = job.model.string();
  m.matching.row_band_px = job.row_band_px;
  m.ransac->threshold_px = 1.0;
  return [m, &stats](const ImageF& left, const ImageF& right) {
    match::MatchResult result = match::match_images(left, right, m);
    stats = result.stats;
    return result.matches;
  };
}

namespace {

// The median of the survey's heights, not the middle of their range: the range reaches the
// tallest roofs, and the overlap at their height would crop the ground the right image sees.
double median_height(const PairSurvey& survey) {
  std::vector<double> h;
  for (const SurveyMatch& m : survey.matches) h.push_back(m.h);
  if (h.empty()) return 0.5 * (survey.heights[0] + survey.heights[1]);
  return detail::quantile(std::move(h), 0.5);
}

void write_rectified(const fs::path& path, const ImageF& image, WarpMode mode,
                     const io::OutputFormat& raster_format) {
  io::WriteOptions w;
  w.use(raster_format);
  if (mode == WarpMode::Float) {
    io::write_raster(path, image, w);
    return;
  }
  // Masked pixels (NaN) are written as 0 and declared no data; the grey levels then start at 1
  // so that none of them reads as no data (a shift of one level on the darkest pixels only).
  // Without masks the bytes are the paper's, 0 outside the image included.
  const bool has_masked = std::any_of(image.values().begin(), image.values().end(),
                                      [](float v) { return std::isnan(v); });
  ImageU8 bytes(image.width(), image.height(), image.bands());
  for (std::size_t i = 0; i < image.size(); ++i) {
    const float v = image.data()[i];
    bytes.data()[i] = std::isnan(v) ? 0
                      : has_masked  ? static_cast<std::uint8_t>(std::max(1.0f, v))
                                    : static_cast<std::uint8_t>(v);
  }
  if (has_masked) w.nodata = 0;
  io::write_raster(path, bytes, w);
}

// The table's options as they ran (rectify/options.hpp), with the settings the tool does not
// offer: the polarity probe, the range margin, the DEM and the tile's range rule.
nlohmann::json params_json(const RectifyJob& job, const RectifyOptions& o) {
  nlohmann::json params = rectify_options().params(job);
  params["polarity_probe_m"] = o.polarity_probe_m;
  params["range_margin"] = o.range_margin;
  params["dem"] = job.dem.file.string();
  params["dem_vertical"] = job.dem.vertical;
  params["tile_range"] = job.tile_range == TileRange::Local ? "local" : "pair";
  params["left_masks"] = mask::to_json(job.left_masks);
  params["right_masks"] = mask::to_json(job.right_masks);
  return params;
}

}  // namespace

namespace {

mask::ImageMask place_masks(const std::vector<mask::MaskFile>& files, const rpc::RpcModel& model,
                            std::array<int, 2> size, const RectifyJob& job) {
  if (files.empty()) return {};
  mask::Placement placement;
  placement.rpc = model;
  placement.height = job.options.h_min && job.options.h_max
                         ? 0.5 * (*job.options.h_min + *job.options.h_max)
                         : model.alt_offset;
  placement.dem = job.dem;
  return mask::ImageMask(files, size, placement);
}

}  // namespace

PairInputs read_pair_inputs(const RectifyJob& job) {
  PairInputs pair{load_rpc(job.left, job.left_rpc),
                  load_rpc(job.right, job.right_rpc),
                  image_size(job.left),
                  image_size(job.right),
                  {},
                  {}};
  pair.left_mask = place_masks(job.left_masks, pair.left_rpc, pair.left_size, job);
  pair.right_mask = place_masks(job.right_masks, pair.right_rpc, pair.right_size, job);
  return pair;
}

SurveyOptions survey_options(const RectifyJob& job, const PairInputs& pair) {
  SurveyOptions s;
  if (job.options.roi) {
    const Box& roi = *job.options.roi;
    const double context =
        job.survey_context_px >= 0 ? job.survey_context_px : std::max(roi.width, roi.height);
    s.region = grown_region(roi, context, pair);
  }
  s.h_min = job.options.h_min;
  s.h_max = job.options.h_max;
  s.vertical_gate_px = job.options.vertical_gate_px;
  s.min_matches = job.options.min_matches;
  s.quantile = job.options.quantile;
  s.max_overview_pixels = job.survey_max_pixels;
  return s;
}

void resolve_dem_range(RectifyJob& job, const PairInputs& pair) {
  if (job.dem.empty()) return;
  const Rectification probe = rpc_rectification(pair, job.options);
  std::tie(job.options.h_min, job.options.h_max) =
      dem_altitude_range(job.dem, pair.left_rpc, probe.roi);
}

void check_survey_against_dem(const RectifyJob& job, const PairInputs& pair, PairSurvey& survey) {
  if (job.dem.empty()) return;
  const io::ReferenceDem dem = rpc::dem_under(job.dem, pair.left_rpc, survey.region);
  survey.dem_check = check_against_dem(survey.matches, pair.left_rpc, dem);
}

CanvasWarp make_canvas_warp(const RectifyJob& job, const PairInputs& pair) {
  return [left = job.left, right = job.right, lm = pair.left_mask, rm = pair.right_mask](
             int image, const Homography& h, int w, int hh) {
    return warp_file(image == 0 ? left : right, h, w, hh, WarpMode::Float, image == 0 ? lm : rm);
  };
}

PreliminaryWarp make_preliminary_warp(const RectifyJob& job, const PairInputs& pair) {
  return [left = job.left, right = job.right, lm = pair.left_mask,
          rm = pair.right_mask](const Rectification& r) {
    return std::pair{warp_file(left, r.h_left, r.width, r.height, WarpMode::Float, lm),
                     warp_file(right, r.h_right, r.width, r.height, WarpMode::Float, rm)};
  };
}

namespace {

// The retry of a tile (TileRange::Pair): its own preliminary matching at full resolution gives
// t and s (rectify_pair), and the widened pair range bounds the disparity range from outside.
Rectification rematched_tile(const PairInputs& pair, RectifyOptions options,
                             const PairSurvey& survey, const RectifyJob& job,
                             const Execution& execution) {
  const auto [lo, hi] = retry_altitude_range(survey, options, job.range);
  options.h_min = lo;
  options.h_max = hi;
  match::MatchStats stats;
  Rectification r = rectify_pair(pair, options, make_preliminary_warp(job, pair),
                                 make_rectified_matcher(job, stats), execution);
  r.range_source = r.fallback.empty() ? "pair range, own matches" : "pair range";
  return r;
}

// A tile its masks cover entirely has nothing to match: said as such (the pipeline's unit then
// fails with this reason, exit 5), not as a matcher's "no valid disparity".
void refuse_fully_masked(const ImageF& image, const mask::ImageMask& mask, const fs::path& path) {
  if (mask.empty()) return;
  for (float v : image.values())
    if (std::isfinite(v)) return;
  throw_input_error(path.string(), ": its masks (", mask.file_names(),
                    ") exclude every pixel of this tile: nothing left to match");
}

}  // namespace

RectifiedPair run_rpc_rectify(const RectifyJob& job, const io::Provenance& provenance,
                              const Execution& execution) {
  rectify_options().validate(job);
  std::error_code ec;
  fs::create_directories(job.out_dir, ec);
  if (ec)
    throw_runtime_error("cannot create the output folder ", job.out_dir.string(), " (",
                        ec.message(), "); give a folder this user can write");
  const PairInputs pair = read_pair_inputs(job);
  RectifyJob resolved = job;
  resolve_dem_range(resolved, pair);
  RectifyOptions& options = resolved.options;
  const WarpMode mode = warp_mode_names().parse(job.warp);
  match::MatchStats stats;
  PairSurvey survey;
  if (job.survey) {
    survey = *job.survey;
  } else {
    survey = survey_pair(pair, survey_options(resolved, pair), make_canvas_warp(job, pair),
                         make_rectified_matcher(job, stats), execution);
    survey.matcher = job.matcher;
    survey.match_stats = match::to_json(stats);
    check_survey_against_dem(job, pair, survey);
    write_survey(job.out_dir / "survey.json", survey, "", provenance);
  }
  if (!options.roi)  // what the right image sees at the height of most of the scene
    options.roi =
        survey.range_source == "matches" ? overlap_roi(pair, median_height(survey)) : survey.region;
  Rectification r = job.tile_range == TileRange::Local
                        ? rectify_tile(pair, options, survey, job.tile_range, job.range)
                        : rematched_tile(pair, options, survey, job, execution);
  if (job.test_disparity_shift_px != 0) {
    r.h_right = Homography::translation(job.test_disparity_shift_px, 0) * r.h_right;
    r.translation_t += job.test_disparity_shift_px;
  }
  RectifiedPair result{fs::absolute(job.left),
                       fs::absolute(job.right),
                       job.out_dir / "left.tif",
                       job.out_dir / "right.tif",
                       pair,
                       r,
                       mode,
                       job.matcher,
                       survey.match_stats};
  const ImageF left = warp_file(job.left, r.h_left, r.width, r.height, mode, pair.left_mask);
  const ImageF right = warp_file(job.right, r.h_right, r.width, r.height, mode, pair.right_mask);
  refuse_fully_masked(left, pair.left_mask, job.left);
  refuse_fully_masked(right, pair.right_mask, job.right);
  write_rectified(result.left_image, left, mode, job.raster_format);
  write_rectified(result.right_image, right, mode, job.raster_format);
  write_rectification(job.out_dir / "rect.json", result, params_json(resolved, options),
                      provenance);
  return result;
}

}  // namespace diastereo::rectify
