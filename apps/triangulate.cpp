// triangulate: disparity (sgm-match, monster-infer) → heights, epipolar errors and a coloured
// point cloud (PLY, or LAS 1.4 with --format las), through the two RPCs of its rect.json.

#include "diastereo/triangulate/triangulate.hpp"

#include <iomanip>
#include <iostream>
#include <limits>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/triangulate/options.hpp"

namespace {

using namespace diastereo;

struct Options {
  triangulate::TriangulateJob job;
  std::vector<double> left_roi;
  bool no_cloud = false, no_colours = false, keep_all = false;
};

int run(Options& opt, const cli::Context& ctx) {
  triangulate::TriangulateJob& job = opt.job;
  job.write_cloud = !opt.no_cloud;
  job.colours = !opt.no_colours;
  if (opt.keep_all) job.options.max_epipolar_error_px = std::numeric_limits<double>::infinity();
  if (opt.left_roi.size() == 4)
    job.options.left_roi = Box{opt.left_roi[0], opt.left_roi[1], opt.left_roi[2], opt.left_roi[3]};
  const auto progress = ctx.progress("triangulate");
  const nlohmann::json doc =
      triangulate::run_triangulate(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet()) {
    const nlohmann::json& c = doc["counts"];
    std::cerr << c["points"] << " points of " << c["with_disparity"] << " disparities in "
              << doc["crs"].get<std::string>() << " (" << c["epipolar_rejected"]
              << " beyond the epipolar tolerance, " << c["not_converged"] << " not converged, "
              << c["isolated_removed"] << " isolated), " << std::fixed << std::setprecision(2)
              << doc["timings_s"]["total"].get<double>() << " s\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"triangulate",
       "Triangulates a rectified disparity through the two RPCs of its rect.json: for each "
       "pixel (u, v) with disparity d, the height along the left line of sight of "
       "p = H_left^-1(u, v) that best meets q = H_right^-1(u - d, v) (s2p's iterative "
       "linearisation, per-pixel convergence), then (lon, lat) = localize(p, h). Points farther "
       "than --max-epipolar-error-px from their epipolar curve are dropped. Writes the heights in "
       "the rectified-left grid (float32, metres above the WGS84 ellipsoid, NaN = none) with "
       "the sidecar X.json, the epipolar errors X.epipolar.tif, and a point cloud (binary PLY, "
       "or LAS 1.4 with --format las) in the output CRS (UTM of the scene by default) coloured "
       "from the left image, with its sidecar.",
       "triangulate rect/disp.json -o rect/height.tif\n"
       "  triangulate disp.json -o height.tif --border-trim 32 --t-srs EPSG:32617 "
       "--filter-3d 5 50 --left-grid height_left.tif\n"
       "  triangulate disp.json -o height.tif --format las   # cloud.las"});
  Options opt;
  triangulate::TriangulateJob& job = opt.job;
  CLI::App& app = tool.app();
  tool.add_input("DISPARITY", job.disparity,
                 "disp.json (or disp.tif with its sidecar beside it) from sgm-match / "
                 "monster-infer");
  tool.add_output(job.output, "Output heights GeoTIFF (rectified-left grid)");
  app.add_option("--rect", job.rectification, "rect.json (default: the disparity sidecar's)")
      ->check(CLI::ExistingFile);
  app.add_option("--cloud", job.cloud,
                 "Output cloud (default: cloud.ply, or cloud.las with --format las, beside the "
                 "heights)");
  app.add_flag("--no-cloud", opt.no_cloud, "Do not write the point cloud");
  app.add_flag("--no-colours", opt.no_colours, "Write the cloud without colours");
  app.add_option("--epipolar-error", job.epipolar_error,
                 "Output epipolar-error raster (default: X.epipolar.tif)");
  app.add_option("--left-grid", job.left_grid,
                 "Also write the heights resampled onto the left image grid of the ROI");
  app.add_option("--t-srs", job.t_srs, "Output CRS as EPSG:<code> (default: UTM of the ROI)");
  app.add_flag("--keep-all", opt.keep_all, "Keep every converged point (no epipolar threshold)");
  app.add_option("--left-roi", opt.left_roi,
                 "Keep points whose rounded left pixel is in X Y W H (edges included)")
      ->expected(4);
  cli::add_options(app, triangulate::triangulate_options(), job);
  tool.add_output_format(job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
