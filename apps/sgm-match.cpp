// sgm-match: dense census SGM / MGM matching of a rectified pair (rect.json from rpc-rectify).

#include <iomanip>
#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/stereo/sgm_match.hpp"

namespace {

using namespace diastereo;

struct Options {
  stereo::SgmMatchJob job;
  // The stage's defaults (SgmOptions), shown by --help.
  std::vector<int> census{job.options.census.width, job.options.census.height};
  std::vector<int> range;
  std::string subpixel = stereo::to_string(job.options.subpixel);
  std::string subpixel_from = stereo::subpixel_source_name(job.options.subpixel_from_costs);
  std::string overcount_fix = "auto";
  bool no_left_right = false, no_median = false, no_confidence = false;
};

int run(Options& opt, const cli::Context& ctx) {
  stereo::SgmMatchJob& job = opt.job;
  job.options.census = {opt.census[0], opt.census[1]};
  job.options.subpixel = stereo::parse_subpixel(opt.subpixel);
  job.options.subpixel_from_costs = stereo::parse_subpixel_from_costs(opt.subpixel_from);
  job.options.left_right = !opt.no_left_right;
  job.options.median = !opt.no_median;
  job.options.confidence = !opt.no_confidence;
  if (opt.overcount_fix != "auto") job.options.overcount_fix = opt.overcount_fix == "on";
  if (opt.range.size() == 2) job.range = std::array<int, 2>{opt.range[0], opt.range[1]};
  const auto progress = ctx.progress("sgm-match");
  const nlohmann::json doc =
      stereo::run_sgm_match(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet())
    std::cerr << "disparity " << doc["size"][0] << "x" << doc["size"][1] << " over ["
              << doc["disparity_range"][0] << ", " << doc["disparity_range"][1]
              << "]: " << std::fixed << std::setprecision(1)
              << 100.0 * doc["valid_fraction"].get<double>() << "% valid, " << std::setprecision(2)
              << doc["timings_s"]["total"].get<double>() << " s\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"sgm-match",
       "Dense matching of a rectified pair with census costs and semi-global aggregation "
       "(SGM over 4, 5, 8 or 16 paths, or s2p's MGM with --mgm), winner-take-all, sub-pixel "
       "refinement, optional uniqueness test, 3x3 median, left-right check and speckle filter. "
       "The search range is rect.json's [d_min, d_max] unless --range or per-pixel bounds "
       "rasters are given. Writes the disparity (float32, NaN invalid; left (u, v) matches right "
       "(u - d, v)), a confidence raster (uint8: how many passes agree with the chosen "
       "disparity, 255 = none; --no-confidence skips it) and the sidecar X.json. The memory is "
       "computed before the images are read and refused above --memory-limit-mb.",
       "sgm-match rect/rect.json -o rect/disp.tif\n"
       "  sgm-match rect.json -o disp.tif --mgm --census 7 5 --memory-limit-mb 2000"});
  Options opt;
  stereo::SgmOptions& s = opt.job.options;
  CLI::App& app = tool.app();
  app.add_option("RECT_JSON", opt.job.rectification, "rect.json written by rpc-rectify")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--out", opt.job.output, "Output disparity GeoTIFF")->required();
  CLI::Option* confidence =
      app.add_option("--confidence", opt.job.confidence, "Confidence raster (default: X.conf.tif)");
  app.add_flag("--no-confidence", opt.no_confidence,
               "Write no confidence raster: the disparity alone, 15-20% faster (the passes' own "
               "minima are not searched)")
      ->excludes(confidence);
  app.add_option("--census", opt.census, "Census window W H (odd; up to 9 7)")
      ->expected(2)
      ->capture_default_str();
  app.add_option("--paths", s.paths, "Aggregation paths: 4, 5, 8 or 16 (MGM: 4 or 8)")
      ->check(CLI::IsMember({4, 5, 8, 16}))
      ->capture_default_str();
  app.add_flag("--mgm", s.mgm, "MGM: each recursion averages several neighbours (s2p's 'mgm')");
  app.add_option("--mgm-neighbours", s.mgm_neighbours, "Neighbours per MGM recursion (2 to 4)")
      ->capture_default_str();
  app.add_option("--p1", s.p1, "Penalty of a 1-px disparity step (5x5 census scale)")
      ->capture_default_str();
  app.add_option("--p2", s.p2, "Penalty of a larger step (5x5 census scale)")
      ->capture_default_str();
  app.add_option("--range", opt.range, "Disparity range MIN MAX (default: rect.json's)")
      ->expected(2);
  app.add_option("--bounds-min", opt.job.bounds_min, "Per-pixel minimum disparity raster")
      ->check(CLI::ExistingFile);
  app.add_option("--bounds-max", opt.job.bounds_max, "Per-pixel maximum disparity raster")
      ->check(CLI::ExistingFile);
  app.add_option("--subpixel", opt.subpixel, "none, vfit or parabola")
      ->check(CLI::IsMember({"none", "vfit", "parabola"}))
      ->capture_default_str();
  app.add_option("--subpixel-from", opt.subpixel_from,
                 "Fit on the 3x3 census costs (costs) or on the aggregated S (aggregate, as s2p)")
      ->check(CLI::IsMember({"costs", "aggregate"}))
      ->capture_default_str();
  app.add_option("--uniqueness", s.uniqueness,
                 "Keep a pixel when best < R x the best cost 2+ px away (1: off)")
      ->capture_default_str();
  app.add_flag("--no-lr-check", opt.no_left_right, "Skip the left-right consistency check");
  app.add_option("--lr-tau", s.left_right_tau, "Left-right tolerance (px)")->capture_default_str();
  app.add_flag("--no-median", opt.no_median, "Skip the 3x3 median");
  app.add_option("--speckle-size", s.speckle_size, "Remove regions up to this many px (0: off)")
      ->capture_default_str();
  app.add_option("--speckle-range", s.speckle_range, "Disparity step inside a region (px)")
      ->capture_default_str();
  app.add_option("--rim-jump", s.rim_jump,
                 "Drop pixels this many px above the nearest valid pixel of a row or column "
                 "(foreground rims; 0: off)")
      ->capture_default_str();
  app.add_option("--rim-reach", s.rim_reach, "How far across a hole the rim test looks (px)")
      ->capture_default_str();
  app.add_option("--overcount-fix", opt.overcount_fix,
                 "Choose on S - (paths - 1) C instead of S: on, off, auto (on with --mgm)")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  app.add_option("--memory-limit-mb", s.memory_limit_mb, "Refuse to run above this (MiB)")
      ->capture_default_str();
  tool.add_output_format(opt.job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
