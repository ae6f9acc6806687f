// lightglue-match: keypoint matches between two images (SIFT, AKAZE, or the learned DISK +
// LightGlue), filtered by the RPC epipolar geometry and F-RANSAC, as JSON or CSV.

#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/match/match_job.hpp"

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

match::MatchJob match_job(const Options& opt) {
  match::MatchJob job;
  job.left = opt.left, job.right = opt.right, job.output = opt.output;
  job.csv = opt.csv;
  if (!opt.roi.empty()) job.roi = Window{opt.roi[0], opt.roi[1], opt.roi[2], opt.roi[3]};
  job.png = opt.png;
  job.features = opt.features;
  match::PairMatchOptions& o = job.options;
  o.features.method = match::feature_method_from_string(opt.method);
  o.features.roi = job.roi;
  o.features.max_keypoints = opt.max_keypoints;
  o.learned.model = opt.model;
  o.learned.device = opt.device;
  if (opt.max_keypoints > 0) o.learned.max_keypoints = opt.max_keypoints;
  o.learned.threshold = opt.match_threshold;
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
  return job;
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
  const auto progress = ctx.progress();
  const match::MatchResult result =
      match::run_match(match_job(opt), ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet()) print_stats(result.stats, std::cerr);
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
