// lightglue-match: keypoint matches between two images (SIFT, AKAZE, or the learned DISK +
// LightGlue), filtered by the RPC epipolar geometry and F-RANSAC, as JSON or CSV.

#include <iostream>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/match/lightglue_match.hpp"
#include "diastereo/match/options.hpp"

namespace {

using namespace diastereo;
namespace fs = std::filesystem;
using nlohmann::json;

struct Options {
  match::MatchJob job;
  std::vector<int> roi;  // x y w h in the left image
};

match::MatchJob match_job(const Options& opt) {
  match::MatchJob job = opt.job;
  if (!opt.roi.empty()) job.roi = Window{opt.roi[0], opt.roi[1], opt.roi[2], opt.roi[3]};
  job.options.features.roi = job.roi;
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
      match::run_lightglue_match(match_job(opt), ctx.provenance(), ctx.execution(progress.get()));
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
  app.add_option("LEFT", opt.job.left, "Left (reference) image")->required();
  app.add_option("RIGHT", opt.job.right, "Right image")->required();
  app.add_option("-o,--output", opt.job.output, "Match file: .json, or .csv (+ .json sidecar)")
      ->required();
  cli::add_options(app, match::match_options(), opt.job);
  app.add_option("--roi", opt.roi,
                 "Window of the left image: X Y W H (pixels); the right window follows from "
                 "the RPCs when both images have one")
      ->expected(4);
  app.add_flag("--csv", opt.job.csv, "Write CSV (the output name must end in .csv)");
  app.add_option("--png", opt.job.png, "Also draw the matches side by side into this PNG");
  app.add_option("--features", opt.job.features,
                 "disk-lightglue: also write both images' keypoints, scores and descriptors "
                 "to this JSON file");
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
