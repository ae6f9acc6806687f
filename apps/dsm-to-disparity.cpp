// dsm-to-disparity: GT disparities of a rectified pair from a DSM (the paper's Algorithm 2).

#include <iomanip>
#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/gt/dsm_to_disparity.hpp"

namespace {

using namespace diastereo;

struct Options {
  gt::DsmToDisparityJob job;
  std::string format = "tif";
  gt::NpyExport npy;
  std::vector<double> sentinels;
  int epsg = 0;
};

int run(Options& o, const cli::Context& ctx) {
  if (o.epsg) o.job.dsm_options.epsg = o.epsg;
  if (!o.sentinels.empty()) o.job.dsm_options.sentinels = o.sentinels;
  if (o.format == "npy") {
    if (o.npy.root.empty())
      o.npy.root = o.job.output.parent_path().empty() ? "." : o.job.output.parent_path();
    o.job.npy = o.npy;
  }
  const auto progress = ctx.progress("dsm-to-disparity");
  const nlohmann::json doc =
      gt::run_dsm_to_disparity(o.job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet()) {
    const nlohmann::json& qa = doc["qa"];
    std::cerr << std::fixed << std::setprecision(1) << "GT disparity " << doc["size"][0] << "x"
              << doc["size"][1] << ": " << 100 * qa["valid_fraction"].get<double>() << "% valid";
    if (!qa["disparity"]["median"].is_null())
      std::cerr << ", D in [" << qa["disparity"]["min"].get<double>() << ", "
                << qa["disparity"]["max"].get<double>() << "], |Dv| max " << std::setprecision(3)
                << qa["dv"]["max_abs"].get<double>() << " px";
    std::cerr << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"dsm-to-disparity",
       "Ground-truth disparities of a rectified pair (rect.json) from a DSM, the paper's "
       "Algorithm 2: the DSM upsampled x4 (bilinear), projected into the raw left image with a "
       "max z-buffer, then for every rectified left pixel a bilinear NaN-propagating height "
       "lookup, left RPC localisation, right RPC projection and H_right: D = u - u_R (right "
       "pixel (u - D, v)), float32 with NaN. Writes D, the vertical component Dv (X.dv.tif) and "
       "the sidecar X.json with QA statistics (valid share, range against rect.json's, Dv, "
       "right-frame coverage, and with --matches / --disparity the offset to a matcher). "
       "--format npy also writes the .iio/NPY layout of the paper's MonSter fine-tuning.",
       "dsm-to-disparity rect/rect.json --dsm gt_dsm.tif -o rect/gt_disp.tif\n"
       "  dsm-to-disparity rect.json --dsm OMA_247_DSM.tif -o gt.tif --format npy --npy-root "
       "train"});
  Options o;
  CLI::App& app = tool.app();
  tool.add_input("RECT_JSON", o.job.rectification, "rect.json written by rpc-rectify");
  app.add_option("--dsm", o.job.dsm, "DSM GeoTIFF (heights above the ellipsoid, as the RPCs)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--dsm-txt", o.job.dsm_options.dfc_txt,
                 "DFC2019 <AOI>_DSM.txt of a DSM without georeferencing")
      ->check(CLI::ExistingFile);
  app.add_option("--dsm-epsg", o.epsg, "CRS of a DSM without one");
  app.add_option("--dsm-nodata", o.sentinels, "DSM values meaning no data (default -999)");
  tool.add_output(o.job.output, "Output GT disparity GeoTIFF");
  app.add_option("--dv", o.job.dv_output, "Output Dv GeoTIFF (default X.dv.tif)");
  app.add_option("--upsample", o.job.upsample, "DSM upsampling factor before projection")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--matches", o.job.matches, "Sparse matches (full-image coordinates) for the QA")
      ->check(CLI::ExistingFile);
  app.add_option("--disparity", o.job.disparity, "A matched disparity of the pair for the QA")
      ->check(CLI::ExistingFile);
  app.add_option("--format", o.format, "tif, or npy: also the MonSter training layout")
      ->check(CLI::IsMember({"tif", "npy"}))
      ->capture_default_str();
  app.add_option("--npy-root", o.npy.root,
                 "Root of the training layout (default: the output's folder)");
  app.add_option("--split", o.npy.split, "Pair CSV to list the pair in: synchronic or diachronic")
      ->check(CLI::IsMember({"synchronic", "diachronic"}))
      ->capture_default_str();
  app.add_option("--sift-matches", o.npy.sift_matches, "num_sift_matches of the diachronic CSV")
      ->capture_default_str();
  tool.add_output_format(o.job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(o, ctx); });
}
