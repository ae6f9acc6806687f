// eval-mae: a predicted DSM against the GT DSM as the paper evaluates it
// (docs/design/evaluation.md §6).

#include <iomanip>
#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/eval/eval_mae.hpp"

namespace {

using namespace diastereo;

void print_summary(const nlohmann::json& doc) {
  for (const eval::GtVariant& v : eval::gt_variants()) {
    const nlohmann::json& d = doc["variants"][v.name];
    std::cerr << std::left << std::setw(15) << v.name << std::right;
    if (d["mae"].is_null()) {
      std::cerr << "MAE undefined (" << d["status"].get<std::string>() << ")\n";
      continue;
    }
    std::cerr << std::fixed << std::setprecision(3) << "MAE " << d["mae"].get<double>()
              << " m, RMSE " << d["rmse"].get<double>() << " m, completeness "
              << std::setprecision(1) << 100 * d["completeness"].get<double>() << "%";
    if (!d["registration"].is_null()) {
      const nlohmann::json& r = d["registration"];
      std::cerr << ", shift (" << r["dx"] << ", " << r["dy"] << ") px, dz " << std::setprecision(2)
                << r["dz"].get<double>() << " m";
    }
    std::cerr << "\n";
  }
}

int run(eval::EvalMaeJob& job, bool no_align, const cli::Context& ctx) {
  job.align = !no_align;
  const auto progress = ctx.progress("eval-mae");
  const nlohmann::json doc =
      eval::run_eval_mae(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet()) print_summary(doc);
  for (const eval::GtVariant& v : eval::gt_variants()) {
    const nlohmann::json& r = doc["variants"][v.name]["registration"];
    if (!r.is_null() && r["beyond_search_range"].get<bool>())
      std::cerr << "warning: " << v.name << ": the best shift (" << r["dx"] << ", " << r["dy"]
                << ") is on the edge of the search window (reach ±" << r["reach_px"]
                << " px): the true shift is likely beyond the search range\n";
  }
  const std::string status = doc["status"].get<std::string>();
  if (status != "ok") {
    std::cerr << "error: " << job.prediction.string() << " vs " << job.ground_truth.string()
              << ": MAE undefined (" << status << "); the report " << job.output.string()
              << " says so with null metrics\n";
    return exit_code(ErrorKind::Input);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"eval-mae",
       "Compares a predicted DSM with a GT DSM the way the paper does: the prediction is brought "
       "onto the GT grid, the GT nodata (NaN, the declared nodata, and the sentinels of "
       "--gt-nodata) is masked and counted, and three variants are scored: raw, without trees "
       "and water (CLS 5 and 9, the paper's filtered MAE) and without water (CLS 9). Each is "
       "registered on its own: integer shift by multiscale NCC (+-5 px per level) plus the "
       "mean vertical offset. Metrics: MAE, RMSE, median |e|, NMAD, completeness (|e| < 1 m), "
       "valid fractions, shift. Reads the DFC2019 Track-3 layout (<AOI>_DSM.tif + "
       "<AOI>_DSM.txt + <AOI>_CLS.tif) directly. Writes report.json (sidecar kind "
       "'evaluation'); exit 3 when the MAE is undefined (no overlap, no valid pixel), with the "
       "report written.",
       "eval-mae --pred dsm.tif --gt OMA_247_DSM.tif -o report.json --method sgm --split "
       "diachronic\n"
       "  eval-mae --pred dsm.tif --gt gt_dsm.tif --cls gt_cls.tif -o r.json --quicklook err.png"});
  eval::EvalMaeJob job;
  bool no_align = false;
  std::vector<double> sentinels;
  int epsg = 0;
  CLI::App& app = tool.app();
  app.add_option("--pred", job.prediction, "Predicted DSM (GeoTIFF)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--gt", job.ground_truth, "GT DSM (GeoTIFF, or DFC2019 <AOI>_DSM.tif)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--cls", job.gt.classes,
                 "GT classes (LAS codes); default <AOI>_CLS.tif or gt_cls.tif beside the GT")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-cls", job.gt.no_classes,
               "Ignore any classes file (masked variants undefined)");
  app.add_option("--gt-txt", job.gt.dfc_txt, "DFC2019 <AOI>_DSM.txt (default: beside the GT)")
      ->check(CLI::ExistingFile);
  app.add_option("--gt-epsg", epsg, "CRS of a GT without one (default: from the JAX/OMA prefix)");
  app.add_option("--gt-nodata", sentinels, "GT values meaning no data (default -999)");
  tool.add_output(job.output, "Output report.json");
  app.add_flag("--no-align", no_align, "Compare without registration (no shift, no offset)");
  app.add_option("--search-radius", job.registration.radius, "NCC search radius per level (px)")
      ->capture_default_str();
  app.add_option("--pyramid-min-side", job.registration.min_side,
                 "Halve while the smaller side exceeds this (px)")
      ->capture_default_str();
  app.add_flag(
      "--paper-downsample", job.registration.paper_downsample,
      "Copy the reference's downsample2x quirk (blocks at odd indices) for identical shifts");
  app.add_option("--completeness-threshold", job.completeness_m, "Completeness |e| threshold (m)")
      ->capture_default_str();
  app.add_option("--method", job.labels.method, "Label: method (default: the DSM sidecar's)");
  app.add_option("--dataset", job.labels.dataset, "Label: dataset (default: DFC2019 / synthetic)");
  app.add_option("--aoi", job.labels.aoi, "Label: AOI (default: from the GT name or folder)");
  app.add_option("--split", job.labels.split,
                 "Label: synchronic / diachronic (default: from the path)");
  app.add_option("--pair", job.labels.pair, "Label: pair id (default: from the prediction path)");
  app.add_option("--error-map", job.error_map, "Signed error GeoTIFF (aligned - GT, m)");
  app.add_option("--quicklook", job.quicklook, "Signed error picture (PNG) with a legend");
  app.add_option("--map-variant", job.map_variant, "Variant the error map shows")
      ->check(CLI::IsMember({"raw", "no_trees_water", "no_water"}))
      ->capture_default_str();
  app.add_option("--quicklook-range", job.quicklook_range_m,
                 "Colour scale +-range (m); default from the errors");
  tool.add_output_format(job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) {
    if (epsg) job.gt.epsg = epsg;
    if (!sentinels.empty()) job.gt.sentinels = sentinels;
    return run(job, no_align, ctx);
  });
}
