// sgm-match: dense census SGM / MGM matching of a rectified pair (rect.json from rpc-rectify, or
// two images rectified elsewhere).

#include <iomanip>
#include <iostream>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/stereo/options.hpp"
#include "diastereo/stereo/sgm_match.hpp"

namespace {

using namespace diastereo;

struct Options {
  stereo::SgmMatchJob job;
  std::filesystem::path pair, right;
  std::vector<std::string> left_masks, right_masks;
  std::vector<int> range;
  bool no_confidence = false;
};

int run(Options& opt, const cli::Context& ctx) {
  stereo::SgmMatchJob& job = opt.job;
  const std::optional<double> nodata = job.input.nodata;
  job.input = stereo::pair_source(opt.right.empty() ? std::vector{opt.pair}
                                                    : std::vector{opt.pair, opt.right});
  job.input.nodata = nodata;
  job.input.left_masks = mask::parse_mask_arguments(opt.left_masks, "--left-mask");
  job.input.right_masks = mask::parse_mask_arguments(opt.right_masks, "--right-mask");
  job.options.confidence = !opt.no_confidence;
  if (opt.range.size() == 2) job.range = std::array<int, 2>{opt.range[0], opt.range[1]};
  const auto progress = ctx.progress("sgm-match");
  const nlohmann::json doc =
      stereo::run_sgm_match(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet())
    std::cerr << cli::disparity_summary(doc, " over [" + doc["disparity_range"][0].dump() + ", " +
                                                 doc["disparity_range"][1].dump() + "]")
              << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"sgm-match",
       "Dense matching of a rectified pair with census costs and semi-global aggregation "
       "(SGM over 4, 5, 8 or 16 paths, or s2p's MGM with --mgm), winner-take-all, sub-pixel "
       "refinement, optional uniqueness test, 3x3 median, left-right check and speckle filter. "
       "The pair is rect.json (from rpc-rectify) or two images of one size rectified by any other "
       "tool (LEFT RIGHT, with --range: the mean of their bands, or --band N; their nodata, or "
       "--nodata, is no data). The search range is rect.json's [d_min, d_max] unless --range or "
       "per-pixel bounds rasters are given. Writes the disparity (float32, NaN invalid; left (u, "
       "v) matches right "
       "(u - d, v)), a confidence raster (uint8: how many passes agree with the chosen "
       "disparity, 255 = none; --no-confidence skips it) and the sidecar X.json. The memory is "
       "computed before the images are read and refused above --memory-limit-mb.",
       "sgm-match rect/rect.json -o rect/disp.tif\n"
       "  sgm-match left.tif right.tif --range -64 64 -o disp.tif\n"
       "  sgm-match rect.json -o disp.tif --mgm --census 7 5 --memory-limit-mb 2000"});
  Options opt;
  stereo::SgmOptions& s = opt.job.options;
  CLI::App& app = tool.app();
  tool.add_input("PAIR", opt.pair,
                 "rect.json written by rpc-rectify, or the left image of a pair rectified "
                 "elsewhere (then RIGHT follows)");
  app.add_option("RIGHT", opt.right, "The right image, of the left one's size (with PAIR = LEFT)")
      ->check(CLI::ExistingFile);
  tool.add_output(opt.job.output, "Output disparity GeoTIFF");
  CLI::Option* confidence =
      app.add_option("--confidence", opt.job.confidence, "Confidence raster (default: X.conf.tif)");
  app.add_flag("--no-confidence", opt.no_confidence,
               "Write no confidence raster: the disparity alone, 15-20% faster (the passes' own "
               "minima are not searched)")
      ->excludes(confidence);
  cli::add_options(app, stereo::sgm_options(), s);
  app.add_option("--range", opt.range,
                 "Disparity range MIN MAX (default: rect.json's; needed for LEFT RIGHT)")
      ->expected(2);
  app.add_option("--band", opt.job.band,
                 "Band matched, from 1 (default 0: the mean of the bands; one-band images as "
                 "they are)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--nodata", opt.job.input.nodata,
                 "No-data value of images that declare none (a declared one always counts)");
  app.add_option(
      "--left-mask", opt.left_masks,
      "Mask of the left image as matched, FILE or FILE:GROW (repeat for several): a "
      "raster of its size (non-zero = excluded) or polygons in its pixels (docs/masks.md)");
  app.add_option("--right-mask", opt.right_masks, "Mask of the right image (as --left-mask)");
  app.add_option("--bounds-min", opt.job.bounds_min, "Per-pixel minimum disparity raster")
      ->check(CLI::ExistingFile);
  app.add_option("--bounds-max", opt.job.bounds_max, "Per-pixel maximum disparity raster")
      ->check(CLI::ExistingFile);
  tool.add_output_format(opt.job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
