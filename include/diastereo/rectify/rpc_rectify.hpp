#pragma once
// rpc-rectify as a library call (the executable and the pipeline driver both use it): reads the
// two images' RPCs, rectifies (rectify.hpp), warps both images and writes left.tif, right.tif
// and rect.json into the output folder, images first and rect.json last.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/rectify/survey.hpp"

namespace diastereo::rectify {

struct RectifyJob {
  std::filesystem::path left, right;          // source images
  std::filesystem::path left_rpc, right_rpc;  // empty: the images' own RPC metadata
  // Each image's masks (mask/mask.hpp, docs/masks.md): their pixels become no data as the images
  // are read, for the survey, the matching and the rectified images alike.
  std::vector<mask::MaskFile> left_masks, right_masks;
  std::filesystem::path out_dir;  // receives left.tif, right.tif, rect.json
  // Optional: the altitude range from a reference DEM, and the survey's heights checked
  // against it (survey.json's dem_check; dem_range.hpp).
  io::DemSource dem;
  std::string matcher = "sift";  // sift, akaze or disk-lightglue
  std::filesystem::path model;   // learned matcher model (disk-lightglue)
  std::string warp = "float";    // float or paper
  // The classical matcher looks for a keypoint's match only this many rows above and below it
  // on the rectified canvas (the RPCs' epipolar geometry, up to the pointing error); 0: anywhere.
  double row_band_px = 20;
  RectifyOptions options;          // roi, alt range, margins...
  io::OutputFormat raster_format;  // --of / --co of every raster written
  // The pair's survey (survey.hpp). Without one, the pair is surveyed here over the ROI grown
  // by `survey_context_px` (< 0: by the ROI's larger side) and survey.json is written beside
  // rect.json.
  std::optional<PairSurvey> survey;
  double survey_context_px = -1;
  double survey_max_pixels = 1e6;
  TileRange tile_range = TileRange::Local;
  TileRangeOptions range;
  // A test hook only (the pipeline's DIASTEREO_TEST_TILE_SHIFT_PX): the right image moved by
  // this many pixels after the rectification, as a wrong translation t would, so that every
  // true disparity lies that far below the range and the tile checks must act.
  double test_disparity_shift_px = 0;
};

// The survey options a job implies (its altitude range, gate, minimum matches, region).
SurveyOptions survey_options(const RectifyJob& job, const PairInputs& pair);
// The pair of the job: both RPCs and image sizes, and the masks placed on both images (ground
// masks at the middle of the job's altitude range, or the DEM's heights).
PairInputs read_pair_inputs(const RectifyJob& job);
// The matcher the job names, on a rectified pair in memory; `stats` receives its counts.
RectifiedMatcher make_rectified_matcher(const RectifyJob& job, match::MatchStats& stats);
// With a DEM, the job's altitude range becomes the DEM's over its ROI (dem_range.hpp).
void resolve_dem_range(RectifyJob& job, const PairInputs& pair);
// With a DEM, the survey's matches checked against it (survey.dem_check); `roi` the region.
void check_survey_against_dem(const RectifyJob& job, const PairInputs& pair, PairSurvey& survey);
// The preliminary/overview warp of the job's two images (float, windowed reads).
PreliminaryWarp make_preliminary_warp(const RectifyJob& job, const PairInputs& pair);
// The same for one image at a time, on canvases of any size (the survey's).
CanvasWarp make_canvas_warp(const RectifyJob& job, const PairInputs& pair);

// Runs the job; returns the rectified pair written (rect.json = out_dir / "rect.json").
// Warnings (e.g. the altitude-range fallback) are in pair.rectification.fallback.
// With a DEM, the altitude range of the job is the DEM's over the ROI (dem_range.hpp).
RectifiedPair run_rpc_rectify(const RectifyJob& job, const io::Provenance& provenance,
                              const Execution& execution = {});

}  // namespace diastereo::rectify
