#include "diastereo/match/lightglue_match.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/draw.hpp"
#include "diastereo/match/match_io.hpp"
#include "diastereo/match/options.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::match {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void check_job(const MatchJob& job) {
  match_options().validate(job);
  const bool csv_name = match_format_for(job.output) == MatchFormat::Csv;
  if (job.csv && !csv_name)
    throw_usage_error("csv writes CSV, but the output ", job.output.string(),
                      " does not end in .csv");
  if (!job.features.empty() && job.options.features.method != FeatureMethod::DiskLightGlue)
    throw_usage_error(
        "features writes the learned method's keypoints: it needs method disk-lightglue");
  if (job.roi && (job.roi->width <= 0 || job.roi->height <= 0))
    throw_usage_error("roi X Y W H needs a positive width and height, got ", job.roi->width, " x ",
                      job.roi->height);
}

// The right window that sees the left ROI: from the RPCs when both images have one (over the
// left model's altitude range, widened by the epipolar band), else the same window.
Window right_window(const MatchImage& left, const MatchJob& job, const Window& roi) {
  const io::RasterInfo info = io::raster_info(job.right);
  std::optional<rpc::RpcModel> right_rpc;
  if (left.rpc) {
    try {
      right_rpc = rpc::read_rpc_from_raster(job.right);
    } catch (const Error&) {
      if (job.options.rpc_filter) throw;
    }
  }
  if (left.rpc && right_rpc)
    return right_window_for(*left.rpc, *right_rpc, roi, left.rpc->min_altitude(),
                            left.rpc->max_altitude(), {info.width, info.height},
                            static_cast<int>(std::ceil(job.options.rpc.band_px)));
  const int x1 = std::min(info.width, roi.x + roi.width),
            y1 = std::min(info.height, roi.y + roi.height);
  const Window same{std::max(0, roi.x), std::max(0, roi.y), x1 - std::max(0, roi.x),
                    y1 - std::max(0, roi.y)};
  if (same.empty())
    throw_usage_error("roi lies outside ", job.right.string(), " (", info.width, " x ", info.height,
                      ") and the images have no RPCs to map it");
  return same;
}

json window_json(const std::optional<Window>& w) {
  return w ? json{w->x, w->y, w->width, w->height} : json();
}

// The table's options as they ran (match/options.hpp), with the windows read and the settings
// the tool does not offer.
json params_json(const MatchJob& job, const MatchImage& l, const MatchImage& r) {
  const PairMatchOptions& o = job.options;
  json params = match_options().params(job);
  params["model"] = o.learned.model.empty() ? json() : json(o.learned.model);
  params["roi"] = window_json(o.features.roi);
  params["left_window"] =
      window_json(Window{l.origin.x, l.origin.y, l.pixels.width(), l.pixels.height()});
  params["right_window"] =
      window_json(Window{r.origin.x, r.origin.y, r.pixels.width(), r.pixels.height()});
  params["flann_seed"] = o.matching.seed;
  params["ransac_confidence"] = o.ransac ? json(o.ransac->confidence) : json();
  params["ransac_min_matches"] = o.ransac ? json(o.ransac->min_matches) : json();
  return params;
}

json features_json(const LearnedFeatures& f) {
  json descriptors = json::array();
  for (std::size_t i = 0; i < f.scores.size(); ++i)
    descriptors.push_back(std::vector<float>(f.descriptors.begin() + i * f.dim,
                                             f.descriptors.begin() + (i + 1) * f.dim));
  return json{{"keypoints", f.keypoints}, {"scores", f.scores}, {"descriptors", descriptors}};
}

void write_learned_features(const fs::path& path, const MatchResult& result) {
  if (result.learned_features.size() != 2)
    throw_usage_error(path.string(),
                      ": keypoints are written for the learned method only "
                      "(--method disk-lightglue)");
  io::write_file_atomically(path,
                            json{{"convention", "full-image pixels, integers at pixel centres"},
                                 {"left", features_json(result.learned_features[0])},
                                 {"right", features_json(result.learned_features[1])}}
                                .dump());
}

}  // namespace

MatchResult run_lightglue_match(const MatchJob& job, const io::Provenance& provenance,
                                const Execution& execution) {
  check_job(job);
  const RpcNeed need = job.options.rpc_filter ? RpcNeed::Required
                       : job.roi              ? RpcNeed::IfPresent
                                              : RpcNeed::None;
  const MatchImage left = read_match_image(job.left, job.roi, need);
  const std::optional<Window> rw =
      job.roi ? std::optional<Window>(right_window(left, job, *job.roi)) : std::nullopt;
  const MatchImage right = read_match_image(job.right, rw, need);
  MatchResult result = match_pair(left, right, job.options, execution);
  if (!job.features.empty()) write_learned_features(job.features, result);
  if (!job.png.empty()) write_match_png(job.png, left, right, result.matches);
  const MatchSet set{job.left.string(), job.right.string(), to_string(job.options.features.method),
                     result.matches};
  write_matches(job.output, set,
                {provenance, params_json(job, left, right), to_json(result.stats)});
  return result;
}

}  // namespace diastereo::match
