#include "diastereo/rectify/run.hpp"

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/learned.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rectify/dem_range.hpp"
#include "diastereo/rectify/warp.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::rectify {
namespace {

namespace fs = std::filesystem;

rpc::RpcModel load_rpc(const fs::path& image, const fs::path& rpc_file) {
  return rpc_file.empty() ? rpc::read_rpc_from_raster(image) : rpc::read_rpc(rpc_file);
}

std::array<int, 2> image_size(const fs::path& path) {
  const io::RasterInfo info = io::raster_info(path);
  return {info.width, info.height};
}

// Matches on the preliminary rectified pair: the epipolar lines are rows there, so the
// F-RANSAC of the matcher is a weak check; the vertical gate of the rectification is the strong
// one.
RectifiedMatcher make_matcher(const RectifyJob& job, match::MatchStats& stats) {
  match::PairMatchOptions m;
  if (job.matcher == "disk-lightglue") {
    match::LearnedOptions learned;
    learned.model = job.model.string();
    return [learned, m, &stats](const ImageF& left, const ImageF& right) {
      const match::MatchImage l = match::in_memory_image(left, "rectified left");
      const match::MatchImage r = match::in_memory_image(right, "rectified right");
      match::MatchResult result = match::learned_candidates(l, r, learned);
      result.matches =
          match::apply_geometric_filters(std::move(result.matches), l, r, m, result.stats);
      stats = result.stats;
      return result.matches;
    };
  }
  m.features.method = match::feature_method_from_string(job.matcher);
  return [m, &stats](const ImageF& left, const ImageF& right) {
    match::MatchResult result = match::match_images(left, right, m);
    stats = result.stats;
    return result.matches;
  };
}

void write_rectified(const fs::path& path, const ImageF& image, WarpMode mode,
                     const std::vector<std::string>& creation_options) {
  io::WriteOptions w;
  w.creation_options = creation_options;
  if (mode == WarpMode::Float) {
    io::write_raster(path, image, w);
    return;
  }
  ImageU8 bytes(image.width(), image.height(), image.bands());
  for (std::size_t i = 0; i < image.size(); ++i)
    bytes.data()[i] = static_cast<std::uint8_t>(image.data()[i]);
  io::write_raster(path, bytes, w);
}

nlohmann::json params_json(const RectifyJob& job, const RectifyOptions& o) {
  return {{"roi_margin_px", o.roi_margin_px},
          {"virtual_grid", o.virtual_grid},
          {"polarity_probe_m", o.polarity_probe_m},
          {"margin_px", o.margin_px},
          {"quantile", o.quantile},
          {"vertical_gate_px", o.vertical_gate_px},
          {"min_matches", o.min_matches},
          {"range_margin", o.range_margin},
          {"extend_left", o.extend_left},
          {"matcher", job.matcher},
          {"model", job.model.string()},
          {"warp", job.warp},
          {"dem", job.dem.string()}};
}

}  // namespace

RectifiedPair run_rectify(const RectifyJob& job, const io::Provenance& provenance,
                          const Execution& execution) {
  std::error_code ec;
  fs::create_directories(job.out_dir, ec);
  if (ec)
    throw_usage_error("cannot create output folder ", job.out_dir.string(), ": ", ec.message());
  const PairInputs pair{load_rpc(job.left, job.left_rpc), load_rpc(job.right, job.right_rpc),
                        image_size(job.left), image_size(job.right)};
  RectifyOptions options = job.options;
  if (!job.dem.empty()) {
    const Rectification probe = rpc_rectification(pair, options);
    std::tie(options.h_min, options.h_max) = dem_altitude_range(job.dem, pair.left_rpc, probe.roi);
  }
  const WarpMode mode = parse_warp_mode(job.warp);
  const PreliminaryWarp preliminary = [&](const Rectification& r) {
    return std::pair{warp_file(job.left, r.h_left, r.width, r.height, WarpMode::Float),
                     warp_file(job.right, r.h_right, r.width, r.height, WarpMode::Float)};
  };
  match::MatchStats stats;
  const Rectification r =
      rectify_pair(pair, options, preliminary, make_matcher(job, stats), execution);
  RectifiedPair result{fs::absolute(job.left),
                       fs::absolute(job.right),
                       job.out_dir / "left.tif",
                       job.out_dir / "right.tif",
                       pair,
                       r,
                       mode,
                       job.matcher,
                       match::to_json(stats)};
  write_rectified(result.left_image, warp_file(job.left, r.h_left, r.width, r.height, mode), mode,
                  job.creation_options);
  write_rectified(result.right_image, warp_file(job.right, r.h_right, r.width, r.height, mode),
                  mode, job.creation_options);
  write_rectification(job.out_dir / "rect.json", result, params_json(job, options), provenance);
  return result;
}

}  // namespace diastereo::rectify
