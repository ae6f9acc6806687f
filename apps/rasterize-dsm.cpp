// rasterize-dsm: point clouds (PLY, LAS, or triangulate's pointcloud sidecars) → a georeferenced
// DSM.

#include <iomanip>
#include <iostream>
#include <sstream>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/dsm/options.hpp"
#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/dsm/sources.hpp"
#include "diastereo/mask/mask.hpp"

namespace {

using namespace diastereo;

struct Options {
  dsm::RasterizeJob job;
  std::vector<std::string> inputs, masks;
  std::string crs, t_srs;
};

// One positional argument = one pair; its clouds are separated by commas.
std::vector<std::vector<std::filesystem::path>> groups_of(const std::vector<std::string>& inputs) {
  std::vector<std::vector<std::filesystem::path>> groups;
  for (const std::string& input : inputs) {
    groups.emplace_back();
    std::istringstream parts(input);
    std::string part;
    while (std::getline(parts, part, ','))
      if (!part.empty()) groups.back().push_back(part);
  }
  return groups;
}

int run(Options& opt, const cli::Context& ctx) {
  dsm::RasterizeJob& job = opt.job;
  job.groups = groups_of(opt.inputs);
  job.masks = mask::parse_mask_arguments(opt.masks, "--mask");
  if (!opt.crs.empty()) job.crs_epsg = dsm::parse_epsg(opt.crs, "--crs");
  if (!opt.t_srs.empty()) job.t_srs_epsg = dsm::parse_epsg(opt.t_srs, "--t-srs");
  const auto progress = ctx.progress("rasterize-dsm");
  const nlohmann::json doc =
      dsm::run_rasterize_dsm(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet())
    std::cerr << "dsm " << doc["grid"]["size"][0] << "x" << doc["grid"]["size"][1] << " in "
              << doc["crs"].get<std::string>().substr(0, 40) << ", "
              << doc["aggregation"].get<std::string>() << " of " << doc["counts"]["points_in_grid"]
              << " points: " << std::fixed << std::setprecision(1)
              << 100.0 * doc["counts"]["filled_fraction"].get<double>() << "% of cells, "
              << std::setprecision(2) << doc["timings_s"]["total"].get<double>() << " s\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"rasterize-dsm",
       "Rasterizes point clouds (binary or ASCII PLY with a 'comment crs EPSG:<code>' line, LAS "
       "1.0 to 1.4 with their CRS as WKT or GeoTIFF keys (LAZ is not supported), or the "
       "pointcloud sidecars of triangulate) onto a north-up grid: the union of the clouds' "
       "bounds aligned to multiples of --resolution (s2p's rule), --bounds, or the grid and CRS "
       "of another raster (--like, e.g. the GT LiDAR DSM). Each cell takes the max (default, "
       "the paper's evaluation), mean (s2p), median or min of the heights of the points falling "
       "in it; --radius spreads points to neighbouring cells, --sigma weights the mean by "
       "distance (plyflatten). Each positional argument is one stereo pair: separate several "
       "clouds of the same pair (tiles) with commas; --fusion median rasterizes each pair on the "
       "common grid, registers them in height (each pair's level fitted to the medians of every "
       "two pairs' differences, the fused DSM at the median of those levels) and takes the "
       "per-cell median of the pairs; --fusion "
       "average_if_close also drops cells where the pairs spread more than --fusion-threshold "
       "(s2p). Writes a float32 GeoTIFF (NaN "
       "nodata) and the sidecar X.json.",
       "rasterize-dsm tri/cloud.json -o dsm.tif --resolution 0.5 --quicklook dsm.png\n"
       "  rasterize-dsm p1/t1.ply,p1/t2.ply p2/t1.ply,p2/t2.ply -o dsm.tif --fusion median\n"
       "  rasterize-dsm cloud.ply -o dsm.tif --like GT_DSM.tif --aggregation max --of COG"});
  Options opt;
  dsm::RasterizeJob& job = opt.job;
  CLI::App& app = tool.app();
  app.add_option("INPUTS", opt.inputs,
                 "PLY or LAS clouds or pointcloud sidecars; one argument per pair, tiles of a pair "
                 "separated by commas")
      ->required();
  tool.add_output(job.output, "Output DSM GeoTIFF");
  cli::add_options(app, dsm::rasterize_options(), job);
  app.add_option("--pair-count", job.pair_count,
                 "With fusion: also write the number of pairs per cell (uint16 GeoTIFF)");
  app.add_option("--spread", job.spread,
                 "With fusion: also write the pairs' spread per cell (float32 GeoTIFF, m)");
  app.add_option("--count", job.count, "Also write the number of points per cell (uint32 GeoTIFF)");
  app.add_option("--quicklook", job.quicklook,
                 "Also write a hillshaded colour PNG with scale bar and legend");
  app.add_option("--mask", opt.masks,
                 "Blank the DSM where this mask covers it, FILE or FILE:GROW (repeat for several): "
                 "polygons in any CRS, a georeferenced raster or one of the DSM's grid "
                 "(non-zero = blanked); docs/masks.md");
  app.add_option("--crs", opt.crs,
                 "CRS of clouds that name none (PLY comment, LAS WKT) (EPSG code)");
  app.add_option("--t-srs", opt.t_srs,
                 "Output CRS (EPSG code; default: --like's, else the first cloud's)");
  tool.add_output_format(job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
