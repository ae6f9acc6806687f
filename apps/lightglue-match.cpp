// lightglue-match: keypoint matches between two images (SIFT, AKAZE, or the learned DISK +
// LightGlue), filtered by the RPC epipolar geometry and F-RANSAC, as JSON or CSV.

#include <cmath>
#include <iostream>
#include <optional>

#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/draw.hpp"
#include "diastereo/match/learned.hpp"
#include "diastereo/match/match_io.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rpc/read.hpp"

namespace {

using namespace diastereo;
namespace fs = std::filesystem;
using nlohmann::json;

struct Options {
  std::string left, right, output;
  std::string method = "sift";
  std::string model;
  std::vector<int> roi;  // x y w h in the left image
  bool rpc_filter = false;
  double rpc_band_px = 10;
  double ratio = 0.8;
  bool no_mutual = false;
  bool flann = false;
  double ransac_px = 0.5;  // 0: off
  int max_keypoints = 0;
  bool csv = false;
  std::string png;
  std::string features;          // disk-lightglue: keypoints and descriptors as JSON
  float match_threshold = 0.1f;  // disk-lightglue: LightGlue's filter_threshold
  std::string device = "auto";
};

// The learned matcher gives candidates; run() applies the same RPC band and F-RANSAC as for
// SIFT (RECTIFICATION.md §5.3).
match::MatchResult match_learned(const match::MatchImage& left, const match::MatchImage& right,
                                 const Options& opt) {
  match::LearnedOptions learned;
  learned.model = opt.model;
  learned.device = opt.device;
  if (opt.max_keypoints > 0) learned.max_keypoints = opt.max_keypoints;
  learned.threshold = opt.match_threshold;
  if (opt.features.empty()) return match::learned_candidates(left, right, learned);
  std::array<match::LearnedFeatures, 2> features;
  match::MatchResult result = match::learned_candidates(left, right, learned, &features);
  const auto side = [](const match::LearnedFeatures& f) {
    json descriptors = json::array();
    for (std::size_t i = 0; i < f.scores.size(); ++i)
      descriptors.push_back(std::vector<float>(f.descriptors.begin() + i * f.dim,
                                               f.descriptors.begin() + (i + 1) * f.dim));
    return json{{"keypoints", f.keypoints}, {"scores", f.scores}, {"descriptors", descriptors}};
  };
  io::write_file_atomically(opt.features,
                            json{{"convention", "full-image pixels, integers at pixel centres"},
                                 {"left", side(features[0])},
                                 {"right", side(features[1])}}
                                .dump());
  return result;
}

std::optional<Window> roi_of(const Options& opt) {
  if (opt.roi.empty()) return std::nullopt;
  if (opt.roi[2] <= 0 || opt.roi[3] <= 0)
    throw_usage_error("--roi X Y W H needs a positive width and height, got ", opt.roi[2], " x ",
                      opt.roi[3]);
  return Window{opt.roi[0], opt.roi[1], opt.roi[2], opt.roi[3]};
}

void check_output_format(const Options& opt) {
  const bool csv_name = match::match_format_for(opt.output) == match::MatchFormat::Csv;
  if (opt.csv && !csv_name)
    throw_usage_error("--csv writes CSV, but -o ", opt.output, " does not end in .csv");
}

match::PairMatchOptions pair_options(const Options& opt, const std::optional<Window>& roi) {
  match::PairMatchOptions o;
  if (opt.method != "disk-lightglue")
    o.features.method = match::feature_method_from_string(opt.method);
  o.features.roi = roi;
  o.features.max_keypoints = opt.max_keypoints;
  o.matching.ratio = opt.ratio;
  o.matching.mutual = !opt.no_mutual;
  o.matching.flann = opt.flann;
  o.rpc_filter = opt.rpc_filter;
  o.rpc.band_px = opt.rpc_band_px;
  if (opt.ransac_px > 0) {
    o.ransac = match::RansacOptions{};
    o.ransac->threshold_px = opt.ransac_px;
  } else {
    o.ransac.reset();
  }
  return o;
}

// The right window that sees the left ROI: from the RPCs when both images have one (over the
// left model's altitude range, widened by the epipolar band), else the same window.
Window right_window(const match::MatchImage& left, const Options& opt, const Window& roi) {
  const io::RasterInfo info = io::raster_info(opt.right);
  std::optional<rpc::RpcModel> right_rpc;
  if (left.rpc) {
    try {
      right_rpc = rpc::read_rpc_from_raster(opt.right);
    } catch (const Error&) {
      if (opt.rpc_filter) throw;
    }
  }
  if (left.rpc && right_rpc)
    return match::right_window_for(*left.rpc, *right_rpc, roi, left.rpc->min_altitude(),
                                   left.rpc->max_altitude(), {info.width, info.height},
                                   static_cast<int>(std::ceil(opt.rpc_band_px)));
  const int x1 = std::min(info.width, roi.x + roi.width),
            y1 = std::min(info.height, roi.y + roi.height);
  const Window same{std::max(0, roi.x), std::max(0, roi.y), x1 - std::max(0, roi.x),
                    y1 - std::max(0, roi.y)};
  if (same.empty())
    throw_usage_error("--roi lies outside ", opt.right, " (", info.width, " x ", info.height,
                      ") and the images have no RPCs to map it");
  return same;
}

json window_json(const std::optional<Window>& w) {
  return w ? json{w->x, w->y, w->width, w->height} : json();
}

json params_json(const Options& opt, const match::PairMatchOptions& o, const match::MatchImage& l,
                 const match::MatchImage& r) {
  return {{"method", opt.method},
          {"model", opt.model.empty() ? json() : json(opt.model)},
          {"roi", window_json(o.features.roi)},
          {"left_window",
           window_json(Window{l.origin.x, l.origin.y, l.pixels.width(), l.pixels.height()})},
          {"right_window",
           window_json(Window{r.origin.x, r.origin.y, r.pixels.width(), r.pixels.height()})},
          {"max_keypoints", opt.max_keypoints},
          {"ratio", o.matching.ratio},
          {"mutual", o.matching.mutual},
          {"flann", o.matching.flann},
          {"flann_seed", o.matching.seed},
          {"rpc_filter", o.rpc_filter},
          {"rpc_band_px", o.rpc.band_px},
          {"ransac_px", o.ransac ? json(o.ransac->threshold_px) : json()},
          {"ransac_confidence", o.ransac ? json(o.ransac->confidence) : json()},
          {"ransac_min_matches", o.ransac ? json(o.ransac->min_matches) : json()}};
}

void print_stats(const match::MatchStats& s, std::ostream& out) {
  out << s.method << ": " << s.keypoints_left << " + " << s.keypoints_right << " keypoints, "
      << s.after_ratio << " pass the ratio test, " << s.after_mutual << " mutual";
  if (s.after_rpc_filter) out << ", " << *s.after_rpc_filter << " in the RPC epipolar band";
  out << ", " << s.after_ransac << " after F-RANSAC";
  if (!s.ransac_note.empty()) out << " (" << s.ransac_note << ")";
  out.precision(3);
  out << "; " << s.seconds_features << " s features, " << s.seconds_matching << " s matching\n";
  if (s.matches == 0) out << "warning: no match survived the filters\n";
}

int run(const Options& opt, const cli::Context& ctx) {
  check_output_format(opt);
  const std::optional<Window> roi = roi_of(opt);
  const match::RpcNeed need = opt.rpc_filter ? match::RpcNeed::Required
                              : roi          ? match::RpcNeed::IfPresent
                                             : match::RpcNeed::None;
  const match::MatchImage left = match::read_match_image(opt.left, roi, need);
  const std::optional<Window> rw =
      roi ? std::optional<Window>(right_window(left, opt, *roi)) : std::nullopt;
  const match::MatchImage right = match::read_match_image(opt.right, rw, need);

  const bool learned = opt.method == "disk-lightglue";
  const match::PairMatchOptions options = pair_options(opt, roi);
  match::MatchResult result;
  const auto progress = ctx.progress();
  if (learned) {
    result = match_learned(left, right, opt);
    result.stats.method = opt.method;
    result.matches = match::apply_geometric_filters(std::move(result.matches), left, right, options,
                                                    result.stats);
  } else {
    result = match::match_pair(left, right, options, ctx.execution(progress.get()));
  }
  if (!ctx.quiet()) print_stats(result.stats, std::cerr);

  if (!opt.png.empty()) match::write_match_png(opt.png, left, right, result.matches);
  const match::MatchSet set{opt.left, opt.right, opt.method, result.matches};
  const io::Provenance provenance = ctx.provenance();
  match::write_matches(opt.output, set,
                       {provenance, params_json(opt, options, left, right), to_json(result.stats)});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"lightglue-match",
       "Match keypoints between two images and write the matches in full-image pixel "
       "coordinates (0-based, integers at pixel centres) as JSON, or CSV with a JSON sidecar. "
       "Methods: OpenCV SIFT (default) or AKAZE with Lowe's ratio test and a mutual check, or "
       "the learned DISK + LightGlue (needs --model and a LibTorch build). Filters: the "
       "epipolar band predicted by the two RPCs (--rpc-filter) and a fundamental-matrix RANSAC. "
       "Any pixel type; images are stretched robustly to 8 bit, NaN pixels host no keypoints. "
       "Deterministic: the same inputs give the same matches whatever the thread count.",
       "lightglue-match img_01.tif img_02.tif -o matches.json --rpc-filter\n"
       "  lightglue-match a.tif b.tif -o m.csv --method akaze --roi 0 0 512 512 --png m.png"});
  Options opt;
  CLI::App& app = tool.app();
  app.add_option("LEFT", opt.left, "Left (reference) image")->required();
  app.add_option("RIGHT", opt.right, "Right image")->required();
  app.add_option("-o,--output", opt.output, "Match file: .json, or .csv (+ .json sidecar)")
      ->required();
  app.add_option("--method", opt.method, "sift, akaze or disk-lightglue")
      ->check(CLI::IsMember({"sift", "akaze", "disk-lightglue"}))
      ->capture_default_str();
  app.add_option("--model", opt.model, "Learned model file (disk-lightglue)");
  app.add_option("--device", opt.device, "Device of the learned model: auto, cpu, cuda or cuda:N")
      ->capture_default_str();
  app.add_option("--roi", opt.roi,
                 "Window of the left image: X Y W H (pixels); the right window follows from "
                 "the RPCs when both images have one")
      ->expected(4);
  app.add_flag("--rpc-filter", opt.rpc_filter,
               "Keep matches within --rpc-band px of the epipolar lines the RPCs predict");
  app.add_option("--rpc-band", opt.rpc_band_px, "Epipolar band of --rpc-filter (px)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--ratio", opt.ratio, "Lowe ratio test threshold (>= 1: off)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--no-mutual", opt.no_mutual, "Do not require mutual nearest neighbours");
  app.add_flag("--flann", opt.flann,
               "Approximate search: FLANN KD-trees (SIFT) or LSH (AKAZE), seeded");
  app.add_option("--ransac", opt.ransac_px, "F-RANSAC threshold in px (0: no RANSAC)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-keypoints", opt.max_keypoints,
                 "Keep the N strongest keypoints per image (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--csv", opt.csv, "Write CSV (the output name must end in .csv)");
  app.add_option("--png", opt.png, "Also draw the matches side by side into this PNG");
  app.add_option("--match-threshold", opt.match_threshold,
                 "disk-lightglue: keep matches whose LightGlue score exceeds this (LightGlue's "
                 "filter_threshold)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--features", opt.features,
                 "disk-lightglue: also write both images' keypoints, scores and descriptors "
                 "to this JSON file");
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
