#include "diastereo/eval/eval_mae.hpp"

#include <cmath>
#include <optional>

#include "diastereo/core/error.hpp"
#include "diastereo/eval/error_map.hpp"
#include "diastereo/eval/metrics.hpp"
#include "diastereo/eval/resample.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/quicklook.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::eval {
namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<GtVariant>& gt_variants() {
  static const std::vector<GtVariant> variants = {{"raw", "mae", false, false},
                                                  {"no_trees_water", "mae_filtered", true, true},
                                                  {"no_water", "mae_no_water", false, true}};
  return variants;
}

namespace {

json optional_json(const std::optional<double>& v) {
  return v ? json(*v) : json();
}

std::string read_method_from_sidecar(const fs::path& prediction) {
  const fs::path sidecar = io::sidecar_path_for(prediction);
  if (!fs::exists(sidecar)) return {};
  try {
    const json doc = json::parse(io::read_file(sidecar));
    for (const char* key : {"method", "/params/method"}) {
      const json::json_pointer p(key[0] == '/' ? key : std::string("/") + key);
      if (doc.contains(p) && doc.at(p).is_string()) return doc.at(p).get<std::string>();
    }
  } catch (const std::exception&) {
    // A sidecar we cannot parse gives no label; it is not an input of the evaluation.
  }
  return {};
}

bool synthetic_scene_beside(const fs::path& gt) {
  const fs::path scene = gt.parent_path() / "scene.json";
  if (!fs::exists(scene)) return false;
  try {
    return json::parse(io::read_file(scene)).value("schema", "") == "diastereo.synthetic_scene";
  } catch (const std::exception&) {
    return false;
  }
}

ImageF masked_ground_truth(const GroundTruth& gt, const GtVariant& v, long& removed) {
  ImageF out = gt.dsm;
  removed = 0;
  if (!gt.classes || !(v.remove_trees || v.remove_water)) return out;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::uint8_t c = gt.classes->data()[i];
    if ((v.remove_trees && c == kClassTrees) || (v.remove_water && c == kClassWater)) {
      removed += std::isfinite(out.data()[i]);
      out.data()[i] = NAN;
    }
  }
  return out;
}

struct VariantResult {
  json doc;
  ImageF error;
};

VariantResult evaluate_variant(const GroundTruth& gt, const Resampled& pred, const GtVariant& v,
                               const EvalMaeJob& job) {
  VariantResult out;
  json& d = out.doc;
  d["paper_column"] = v.paper_column;
  d["removed_classes"] = json::array();
  if (v.remove_trees) d["removed_classes"].push_back(kClassTrees);
  if (v.remove_water) d["removed_classes"].push_back(kClassWater);
  const auto undefined = [&](const char* status) {
    d["status"] = status;
    for (const char* k : {"mae", "rmse", "median_abs", "nmad", "mean_signed", "completeness"})
      d[k] = nullptr;
    d["registration"] = nullptr;
  };
  if ((v.remove_trees || v.remove_water) && !gt.classes) {
    undefined("no_classes");
    return out;
  }
  long removed = 0;
  const ImageF masked = masked_ground_truth(gt, v, removed);
  d["masked_cells"] = removed;
  if (pred.overlap_cells == 0) {
    undefined("no_overlap");
    return out;
  }
  Registration reg;
  if (job.align) reg = register_dsm(masked, pred.values, job.registration);
  const ImageF aligned = job.align ? apply_registration(pred.values, reg) : pred.values;
  const DsmMetrics m = dsm_metrics(masked, aligned, job.completeness_m);
  d["status"] = m.gt_valid == 0 ? "no_gt_pixels" : m.covalid == 0 ? "no_valid_pixels" : "ok";
  d["mae"] = optional_json(m.mae);
  d["rmse"] = optional_json(m.rmse);
  d["median_abs"] = optional_json(m.median_abs);
  d["nmad"] = optional_json(m.nmad);
  d["mean_signed"] = optional_json(m.mean_signed);
  d["completeness"] = optional_json(m.completeness);
  const double cells = static_cast<double>(m.grid_cells);
  d["cells"] = {{"grid", m.grid_cells},
                {"gt_valid", m.gt_valid},
                {"pred_valid", m.pred_valid},
                {"covalid", m.covalid}};
  d["gt_valid_fraction"] = m.gt_valid / cells;
  d["pred_valid_fraction"] = m.pred_valid / cells;
  d["covalid_fraction_of_gt"] = m.gt_valid ? double(m.covalid) / m.gt_valid : 0.0;
  if (job.align && m.covalid) {
    const double res_x = std::abs(gt.grid.geotransform[1]),
                 res_y = std::abs(gt.grid.geotransform[5]);
    d["registration"] = {{"dx", reg.dx},
                         {"dy", reg.dy},
                         {"dz", reg.dz},
                         {"shift_m", {reg.dx * res_x, reg.dy * res_y}},
                         {"ncc", std::isfinite(reg.ncc) ? json(reg.ncc) : json()},
                         {"levels", reg.levels},
                         {"reach_px", reg.reach},
                         {"beyond_search_range", reg.beyond_search_range}};
  } else {
    d["registration"] = nullptr;
  }
  out.error = signed_error(masked, aligned);
  return out;
}

void check_job(const EvalMaeJob& job) {
  bool known = false;
  for (const GtVariant& v : gt_variants()) known |= job.map_variant == v.name;
  if (!known)
    throw_usage_error("map_variant must be raw, no_trees_water or no_water, got '", job.map_variant,
                      "'");
  if (!(job.completeness_m > 0)) throw_usage_error("the completeness threshold must be > 0 m");
  if (job.output.empty()) throw_usage_error("no output report path given");
}

void write_maps(const EvalMaeJob& job, const GroundTruth& gt, const ImageF& error) {
  if (!job.error_map.empty()) {
    io::WriteOptions o;
    o.geotransform = gt.grid.geotransform, o.crs = gt.grid.crs;
    o.use(job.raster_format);
    o.band_descriptions = {"aligned prediction - GT (m)"};
    io::write_raster(job.error_map, error, o);
  }
  if (!job.quicklook.empty()) {
    const double range =
        job.quicklook_range_m > 0 ? job.quicklook_range_m : error_picture_range(error);
    io::write_png(job.quicklook, error_picture(error, range));
  }
}

json labels_json(const EvalLabels& l) {
  return {{"method", l.method},
          {"dataset", l.dataset},
          {"aoi", l.aoi},
          {"split", l.split},
          {"pair", l.pair}};
}

json params_json(const EvalMaeJob& job) {
  return {{"align", job.align},
          {"search_radius_px", job.registration.radius},
          {"pyramid_min_side_px", job.registration.min_side},
          {"paper_downsample", job.registration.paper_downsample},
          {"completeness_threshold_m", job.completeness_m},
          {"gt_sentinels", job.gt.sentinels},
          {"gt_epsg", job.gt.epsg ? json(*job.gt.epsg) : json()},
          {"map_variant", job.map_variant}};
}

}  // namespace

EvalLabels default_labels(const EvalMaeJob& job) {
  EvalLabels l = job.labels;
  const std::string gt_name = job.ground_truth.filename().string();
  const bool dfc = dfc_city_epsg(gt_name).has_value() && !dfc_aoi(gt_name).empty();
  const fs::path gt_dir = fs::absolute(job.ground_truth).parent_path();
  if (l.aoi.empty()) l.aoi = dfc ? dfc_aoi(gt_name) : gt_dir.filename().string();
  if (l.dataset.empty())
    l.dataset = dfc                                        ? "DFC2019"
                : synthetic_scene_beside(job.ground_truth) ? "synthetic"
                                                           : "unknown";
  if (l.split.empty()) {
    l.split = "unknown";
    for (const auto& part : fs::absolute(job.prediction))
      if (part == "synchronic" || part == "diachronic") l.split = part.string();
  }
  if (l.method.empty()) l.method = read_method_from_sidecar(job.prediction);
  if (l.method.empty()) l.method = "unknown";
  if (l.pair.empty()) {
    const std::string stem = job.prediction.stem().string();
    l.pair = (stem == "dsm" || stem == "pred_dsm")
                 ? fs::absolute(job.prediction).parent_path().filename().string()
                 : stem;
  }
  return l;
}

json run_eval_mae(const EvalMaeJob& job, const io::Provenance& provenance,
                  const Execution& execution) {
  check_job(job);
  Progress& progress = execution.progress_sink();
  const GroundTruth gt = read_ground_truth(job.ground_truth, job.gt);
  const Grid pred_grid = read_grid(job.prediction);
  const io::RasterInfo pred_info = io::raster_info(job.prediction);
  if (pred_info.band_count() != 1)
    throw_input_error(job.prediction.string(), ": a predicted DSM must have 1 band, it has ",
                      pred_info.band_count());
  const Resampled pred = resample_to_grid(io::read_raster(job.prediction), pred_grid, gt.grid);
  progress.update(0.1, "read");

  json variants = json::object(), mae = json::object();
  ImageF map_error;
  for (std::size_t k = 0; k < gt_variants().size(); ++k) {
    const GtVariant& v = gt_variants()[k];
    VariantResult r = evaluate_variant(gt, pred, v, job);
    mae[v.name] = r.doc["mae"];
    if (job.map_variant == v.name) map_error = std::move(r.error);
    variants[v.name] = std::move(r.doc);
    progress.update(0.1 + 0.8 * double(k + 1) / gt_variants().size(), v.name);
  }
  if (map_error.empty()) map_error = ImageF(gt.grid.width, gt.grid.height, 1, NAN);

  const fs::path sidecar = job.output;
  if (!sidecar.parent_path().empty()) fs::create_directories(sidecar.parent_path());
  write_maps(job, gt, map_error);

  json inputs = {
      {"prediction", io::path_for_sidecar(sidecar, fs::absolute(job.prediction))},
      {"ground_truth", io::path_for_sidecar(sidecar, fs::absolute(job.ground_truth))},
      {"classes",
       gt.classes ? json(io::path_for_sidecar(sidecar, fs::absolute(gt.classes_path))) : json()}};
  if (gt.grid_source != "geotiff")
    inputs["dsm_txt"] = io::path_for_sidecar(sidecar, fs::absolute(gt.grid_source));
  json doc = io::make_sidecar(kEvaluationKind, provenance, inputs, params_json(job));
  doc["labels"] = labels_json(default_labels(job));
  doc["status"] = variants["raw"]["status"];
  doc["mae"] = mae;
  doc["variants"] = variants;
  doc["grid"] = {
      {"size", {gt.grid.width, gt.grid.height}},
      {"geotransform", gt.grid.geotransform},
      {"crs", gt.grid.epsg ? json("EPSG:" + std::to_string(*gt.grid.epsg)) : json(gt.grid.crs)},
      {"source", gt.grid_source == "geotiff" ? "geotiff" : "dfc_txt"}};
  doc["gt_nodata"] = {{"nan", gt.nodata.nan},
                      {"declared", gt.nodata.declared},
                      {"sentinel", gt.nodata.sentinel},
                      {"total", gt.nodata.total()}};
  doc["classes"] =
      gt.classes ? json{{"resized_nearest", gt.classes_resized}, {"file_size", gt.classes_size}}
                 : json();
  doc["prediction_resampling"] = {{"method", pred.method}, {"overlap_cells", pred.overlap_cells}};
  json files = json::object();
  if (!job.error_map.empty())
    files["error_map"] = io::path_for_sidecar(sidecar, fs::absolute(job.error_map));
  if (!job.quicklook.empty())
    files["quicklook"] = io::path_for_sidecar(sidecar, fs::absolute(job.quicklook));
  files["error_map_variant"] = job.map_variant;
  doc["files"] = files;
  doc["error_convention"] =
      "e = aligned prediction - GT (m); aligned(x, y) = pred(x + dx, y + dy) + dz";
  io::write_sidecar(sidecar, doc);
  progress.update(1.0, "done");
  return doc;
}

}  // namespace diastereo::eval
