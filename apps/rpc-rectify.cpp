// rpc-rectify: epipolar rectification of an RPC image pair, safe for multi-date pairs.

#include <iostream>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/rectify/options.hpp"
#include "diastereo/rectify/rpc_rectify.hpp"

namespace {

using namespace diastereo;

struct Options {
  rectify::RectifyJob job;
  std::vector<double> roi, alt_range;
  std::vector<std::string> left_masks, right_masks;
};

int run(Options& opt, const cli::Context& ctx) {
  rectify::RectifyJob& job = opt.job;
  if (opt.roi.size() == 4) job.options.roi = Box{opt.roi[0], opt.roi[1], opt.roi[2], opt.roi[3]};
  if (opt.alt_range.size() == 2)
    job.options.h_min = opt.alt_range[0], job.options.h_max = opt.alt_range[1];
  job.left_masks = mask::parse_mask_arguments(opt.left_masks, "--left-mask");
  job.right_masks = mask::parse_mask_arguments(opt.right_masks, "--right-mask");
  if (const std::string w = io::dem_datum_warning(job.dem); !w.empty())
    std::cerr << "warning: " << w << '\n';
  const auto progress = ctx.progress();
  const rectify::RectifiedPair pair =
      rectify::run_rpc_rectify(job, ctx.provenance(), ctx.execution(progress.get()));
  const rectify::Rectification& r = pair.rectification;
  if (!r.fallback.empty())
    std::cerr << "warning: " << job.left.string() << " / " << job.right.string() << ": "
              << r.fallback << '\n';
  if (!ctx.quiet())
    std::cerr << "rectified " << r.width << "x" << r.height << ", disparity [" << r.d_min << ", "
              << r.d_max << "], " << r.matches_used << "/" << r.matches_found
              << " matches, |vL-vR| median " << r.after.median << " px after s = " << r.vertical_s
              << (r.flipped ? ", flipped" : "") << ", altitude [" << r.h_min << ", " << r.h_max
              << "] m from " << r.range_source << '\n';
  if (!job.dem.empty() && !ctx.quiet())
    if (const auto survey = rectify::read_survey_if_current(job.out_dir / "survey.json", ""))
      if (survey->dem_check)
        std::cerr << "heights against the DEM: median " << survey->dem_check->median_m << " m, MAD "
                  << survey->dem_check->mad_m << " m over " << survey->dem_check->count
                  << " survey matches\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"rpc-rectify",
       "Rectify a pair of RPC images for stereo matching, safely for images taken months apart: "
       "virtual RPC matches give an affine epipolar geometry, rectifying similarities and a shear "
       "at the mean altitude; both images are mirrored if needed so that disparity grows with "
       "altitude. The pair is first surveyed: sparse matches over the ROI grown by "
       "--survey-context-px (on a downsampled overview when large) are triangulated, and the "
       "heights "
       "of those in and around the ROI give its altitude range (quantiles --quantile, plus a "
       "margin) and so its disparity range (minimum = --margin-px), and their vertical residuals "
       "the correction s = median(vL - vR). With fewer than --min-matches usable matches the "
       "range is --alt-range's or the RPC's whole one, loudly. Writes left.tif, right.tif, "
       "rect.json and survey.json into -o.",
       "rpc-rectify img_01.tif img_02.tif -o rect --roi 150 150 700 700\n"
       "  rpc-rectify winter.tif summer.tif -o pair --alt-range -40 60 --warp paper"});
  Options opt;
  CLI::App& app = tool.app();
  tool.add_input("LEFT", opt.job.left, "Left (reference) image");
  tool.add_input("RIGHT", opt.job.right, "Right image");
  tool.add_output(opt.job.out_dir, "Output folder (created)");
  app.add_option("--left-rpc", opt.job.left_rpc,
                 "RPC file of the left image (default: its RPC metadata)");
  app.add_option("--right-rpc", opt.job.right_rpc, "RPC file of the right image");
  app.add_option("--roi", opt.roi, "ROI in left-image pixels: X Y W H (default: the overlap)")
      ->expected(4);
  app.add_option("--alt-range", opt.alt_range, "Altitude range MIN MAX (m, ellipsoidal)")
      ->expected(2);
  app.add_option("--left-mask", opt.left_masks,
                 "Mask of the left image, FILE or FILE:GROW (repeat for several): a raster "
                 "(non-zero = excluded) or polygons; its pixels are no data (docs/masks.md)");
  app.add_option("--right-mask", opt.right_masks, "Mask of the right image (as --left-mask)");
  tool.add_dem(opt.job.dem,
               "the altitude range over the ROI (±100 m), and the survey's heights checked "
               "against it (survey.json dem_check)");
  cli::add_options(app, rectify::rectify_options(), opt.job);
  tool.add_output_format(opt.job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
