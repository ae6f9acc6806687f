#include "diastereo/match/matcher.hpp"

#include <chrono>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/learned.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::match {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

Window whole(const std::array<int, 2>& size) {
  return {0, 0, size[0], size[1]};
}

bool inside(const Window& inner, const Window& outer) {
  return inner.x >= outer.x && inner.y >= outer.y &&
         inner.x + inner.width <= outer.x + outer.width &&
         inner.y + inner.height <= outer.y + outer.height;
}

std::optional<rpc::RpcModel> read_rpc_as_needed(const std::filesystem::path& path, RpcNeed need) {
  if (need == RpcNeed::None) return std::nullopt;
  try {
    return rpc::read_rpc_from_raster(path);
  } catch (const Error& e) {
    if (need == RpcNeed::IfPresent) return std::nullopt;
    throw Error(e.kind(), cat(e.what(), "; the RPC epipolar filter needs the RPCs of both images"));
  }
}

Window chip_window(const MatchImage& image) {
  return {image.origin.x, image.origin.y, image.pixels.width(), image.pixels.height()};
}

// The heights the RPC filter spans: asked for, or the left model's whole altitude range.
std::array<double, 2> filter_heights(const rpc::RpcModel& left, const RpcFilterOptions& options) {
  if (options.altitude_range) return *options.altitude_range;
  return {left.min_altitude(), left.max_altitude()};
}

// The left region where the RPC geometry is fitted: the left chip, reduced to what the right
// chip sees when the RPCs say so (an affine model is only as good as the area it covers).
Window rpc_fit_region(const MatchImage& left, const MatchImage& right,
                      const std::array<double, 2>& heights) {
  const Window left_chip = chip_window(left);
  const Window shared =
      left_overlap(*left.rpc, *right.rpc, left_chip, chip_window(right), heights[0], heights[1]);
  return shared.empty() ? left_chip : shared;
}

Matches apply_rpc_filter(const Matches& matches, const MatchImage& left, const MatchImage& right,
                         const RpcFilterOptions& options, MatchStats& stats) {
  const std::array<double, 2> heights = filter_heights(*left.rpc, options);
  const Window region = rpc_fit_region(left, right, heights);
  const AffineFundamental f = rpc_affine_fundamental(*left.rpc, *right.rpc, pixel_area(region),
                                                     heights[0], heights[1], options.grid);
  stats.rpc_fundamental = f;
  stats.rpc_region = region;
  Matches kept = keep_within_epipolar_band(matches, f, options.band_px);
  stats.after_rpc_filter = kept.size();
  return kept;
}

void require_rpcs(const MatchImage& left, const MatchImage& right) {
  for (const MatchImage* image : {&left, &right})
    if (!image->rpc)
      throw_input_error(image->name,
                        ": no RPC model; the RPC epipolar filter needs the RPCs of both images");
}

Features chip_features(const MatchImage& image, const FeatureOptions& options) {
  return detect_features(image.pixels, options, image.mask, image.origin);
}

}  // namespace

MatchImage read_match_image(const std::filesystem::path& path, const std::optional<Window>& window,
                            RpcNeed need, const mask::ImageMask& masks) {
  const io::RasterInfo info = io::raster_info(path);
  MatchImage image;
  image.name = path.string();
  image.full_size = {info.width, info.height};
  const Window area = window.value_or(whole(image.full_size));
  if (area.empty() || !inside(area, whole(image.full_size)))
    throw_usage_error(path.string(), ": window (x ", area.x, ", y ", area.y, ", ", area.width,
                      " x ", area.height, ") is not inside the image (", info.width, " x ",
                      info.height, ")");
  io::ReadOptions read;
  read.bands = info.band_count() == 3 ? std::vector<int>{1, 2, 3} : std::vector<int>{1};
  read.window = area;
  image.pixels = io::read_raster(path, read);
  masks.blank(image.pixels, area);
  image.origin = {area.x, area.y};
  image.rpc = read_rpc_as_needed(path, need);
  return image;
}

MatchImage in_memory_image(ImageF pixels, std::string name) {
  MatchImage image;
  image.name = std::move(name);
  image.full_size = {pixels.width(), pixels.height()};
  image.pixels = std::move(pixels);
  return image;
}

nlohmann::json to_json(const MatchStats& s) {
  nlohmann::json out = {{"method", s.method},
                        {"keypoints_left", s.keypoints_left},
                        {"keypoints_right", s.keypoints_right},
                        {"after_ratio", s.after_ratio},
                        {"after_mutual", s.after_mutual},
                        {"after_rpc_filter", nullptr},
                        {"after_ransac", s.after_ransac},
                        {"matches", s.matches},
                        {"ransac_applied", s.ransac_applied},
                        {"ransac_note", s.ransac_note},
                        {"seconds",
                         {{"features", s.seconds_features},
                          {"matching", s.seconds_matching},
                          {"filtering", s.seconds_filtering}}}};
  if (s.after_rpc_filter) out["after_rpc_filter"] = *s.after_rpc_filter;
  if (s.rpc_fundamental) {
    const AffineFundamental& f = *s.rpc_fundamental;
    out["rpc_affine_fundamental"] = {f.a, f.b, f.c, f.d, f.e};
  }
  if (s.rpc_region)
    out["rpc_region"] = {s.rpc_region->x, s.rpc_region->y, s.rpc_region->width,
                         s.rpc_region->height};
  return out;
}

namespace {

// The networks give keypoints and candidates at once; the geometric stages are the same.
MatchResult match_learned(const MatchImage& left, const MatchImage& right,
                          const PairMatchOptions& options, Progress& progress) {
  if (options.rpc_filter) require_rpcs(left, right);
  progress.update(0.0, "networks");
  Clock::time_point start = Clock::now();
  std::array<LearnedFeatures, 2> features;
  MatchResult result = learned_candidates(left, right, options.learned, &features);
  result.stats.seconds_features = seconds_since(start);
  progress.update(0.95, "filtering");
  start = Clock::now();
  result.matches =
      apply_geometric_filters(std::move(result.matches), left, right, options, result.stats);
  result.stats.seconds_filtering = seconds_since(start);
  result.learned_features = {std::move(features[0]), std::move(features[1])};
  progress.update(1.0);
  return result;
}

}  // namespace

MatchResult match_pair(const MatchImage& left, const MatchImage& right,
                       const PairMatchOptions& options, const Execution& execution) {
  Progress& progress = execution.progress_sink();
  if (options.features.method == FeatureMethod::DiskLightGlue)
    return match_learned(left, right, options, progress);
  MatchResult result;
  MatchStats& stats = result.stats;
  stats.method = to_string(options.features.method);
  if (options.rpc_filter) require_rpcs(left, right);  // before the expensive part

  Clock::time_point start = Clock::now();
  progress.update(0.0, "features");
  const Features lf = chip_features(left, options.features);
  progress.update(0.4, "features");
  FeatureOptions right_options = options.features;
  right_options.roi.reset();  // the right chip is already the window that sees the left ROI
  const Features rf = chip_features(right, right_options);
  stats.keypoints_left = lf.size();
  stats.keypoints_right = rf.size();
  stats.seconds_features = seconds_since(start);
  progress.update(0.8, "matching");

  start = Clock::now();
  DescriptorMatchCounts counts;
  Matches matches = match_descriptors(lf, rf, options.matching, &counts);
  stats.after_ratio = counts.after_ratio;
  stats.after_mutual = counts.after_mutual;
  stats.seconds_matching = seconds_since(start);
  progress.update(0.95, "filtering");

  start = Clock::now();
  matches = apply_geometric_filters(std::move(matches), left, right, options, stats);
  stats.seconds_filtering = seconds_since(start);
  progress.update(1.0);
  result.matches = std::move(matches);
  return result;
}

Matches apply_geometric_filters(Matches matches, const MatchImage& left, const MatchImage& right,
                                const PairMatchOptions& options, MatchStats& stats) {
  if (options.rpc_filter) {
    require_rpcs(left, right);
    matches = apply_rpc_filter(matches, left, right, options.rpc, stats);
  }
  if (options.ransac) {
    RansacReport report;
    matches = keep_fundamental_inliers(matches, *options.ransac, &report);
    stats.ransac_applied = report.applied;
    stats.ransac_note = report.note;
  } else {
    stats.ransac_note = "off";
  }
  stats.after_ransac = matches.size();
  stats.matches = matches.size();
  return matches;
}

MatchResult match_images(const ImageF& left, const ImageF& right, const PairMatchOptions& options,
                         const Execution& execution) {
  return match_pair(in_memory_image(left, "left image"), in_memory_image(right, "right image"),
                    options, execution);
}

}  // namespace diastereo::match
