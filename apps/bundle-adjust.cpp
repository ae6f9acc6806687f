// bundle-adjust: several images with RPCs → one image-space shift per image that makes their
// RPCs agree, written as corrected RPC sidecars (docs/bundle-adjust.md).

#include <iomanip>
#include <iostream>

#include "diastereo/bundle/bundle_adjust.hpp"
#include "diastereo/bundle/options.hpp"
#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/mask/mask.hpp"

namespace {

using namespace diastereo;

struct Options {
  bundle::BundleJob job;
  std::vector<std::string> images;
  std::vector<std::string> rpcs, masks;
  std::vector<int> roi;
  std::vector<double> altitude_range;
};

int run(Options& opt, const cli::Context& ctx) {
  bundle::BundleJob& job = opt.job;
  if (!opt.rpcs.empty() && opt.rpcs.size() != opt.images.size())
    throw_usage_error("--rpc: give one RPC file per image (", opt.images.size(),
                      "), or '-' for an image's own metadata; got ", opt.rpcs.size());
  for (std::size_t k = 0; k < opt.images.size(); ++k) {
    const std::string rpc = opt.rpcs.empty() ? "-" : opt.rpcs[k];
    job.images.push_back(
        {opt.images[k], rpc == "-" ? std::filesystem::path() : std::filesystem::path(rpc), {}});
  }
  for (const std::string& m : opt.masks) {  // "K=FILE[:GROW]", K the image's 0-based index
    const std::size_t eq = m.find('=');
    std::size_t k = opt.images.size();
    try {
      if (eq != std::string::npos && eq > 0) k = std::stoul(m.substr(0, eq));
    } catch (const std::exception&) {
    }
    if (k >= opt.images.size())
      throw_usage_error("--mask ", m,
                        ": expected K=FILE or K=FILE:GROW with K the index of one "
                        "of the ",
                        opt.images.size(), " images (0-based)");
    job.images[k].masks.push_back(mask::parse_mask_argument(m.substr(eq + 1), "--mask"));
  }
  if (opt.roi.size() == 4) job.roi = Window{opt.roi[0], opt.roi[1], opt.roi[2], opt.roi[3]};
  if (opt.altitude_range.size() == 2)
    job.altitude_range = std::array<double, 2>{opt.altitude_range[0], opt.altitude_range[1]};
  const auto progress = ctx.progress("bundle-adjust");
  const bundle::BundleResult result =
      bundle::run_bundle_adjust(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet()) {
    const nlohmann::json& r = result.report;
    std::cerr << std::fixed << std::setprecision(3) << r["tracks"]["inliers"] << " tracks ("
              << r["tracks"]["three_images_or_more"] << " seen by 3+ images), RMS "
              << r["rms_before_px"].get<double>() << " -> " << r["rms_after_px"].get<double>()
              << " px\n";
    for (const nlohmann::json& image : r["images"])
      std::cerr << "  " << image["rpc"].get<std::string>() << ": dx "
                << image["dx_px"].get<double>() << " px, dy " << image["dy_px"].get<double>()
                << " px\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"bundle-adjust",
       "Makes the RPCs of several images agree: SIFT tie points between every pair of images "
       "(ratio test, mutual check, RPC epipolar band), linked into tracks across images, and "
       "one image-space shift per image solved by robust least squares. A common translation "
       "of the ground cannot be seen by tie points: no image is held fixed, the correction of "
       "least total size is chosen (one odd image of several is the one that moves), and with "
       "--dem the heights are anchored to the DEM. Writes NN_<image>.rpc.json per image "
       "(the RPC with the shift in its offsets; rpc-info shows it) and bundle.json.",
       "bundle-adjust a.tif b.tif c.tif -o ba\n"
       "  bundle-adjust a.tif b.tif --rpc a_RPC.TXT b_RPC.TXT -o ba --roi 0 0 2000 2000"});
  Options opt;
  CLI::App& app = tool.app();
  tool.add_input("IMAGES", opt.images, "The images; the first is the reference");
  tool.add_output(opt.job.output_dir, "Output folder");
  app.add_option("--rpc", opt.rpcs, "One RPC file per image ('-': the image's own metadata)");
  app.add_option("--mask", opt.masks,
                 "K=FILE[:GROW]: a mask of image K (0-based; repeat for several), no tie point "
                 "on it (docs/masks.md)");
  app.add_option("--roi", opt.roi, "X Y W H: the area of the first image to tie (default: all)")
      ->expected(4);
  app.add_option("--altitude-range", opt.altitude_range,
                 "MIN MAX heights of the scene (default: the first RPC's validity range)")
      ->expected(2);
  tool.add_dem(opt.job.dem,
               "the tie points' median height is anchored to it, which also corrects a single "
               "pair");
  cli::add_options(app, bundle::bundle_options(), opt.job);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
