#include <algorithm>
#include <chrono>
#include <cstdlib>

#include "diastereo/core/error.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/pipeline/diastereo.hpp"
#include "diastereo/pipeline/guard.hpp"
#include "diastereo/pipeline/images.hpp"
#include "diastereo/pipeline/survey.hpp"
#include "diastereo/rectify/rpc_rectify.hpp"
#include "diastereo/stereo/monster_infer.hpp"
#include "diastereo/stereo/sgm_match.hpp"
#include "diastereo/triangulate/triangulate.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct UnitPaths {
  fs::path dir, rect, disparity, heights, cloud, cloud_sidecar, record;
};

// The cloud's name follows the config's point_cloud.format: cloud.ply or cloud.las.
std::string cloud_name(const Plan& plan) {
  return "cloud" + io::extension_of(plan.config.point_cloud.format);
}

UnitPaths paths_of(const Plan& plan, const fs::path& dir) {
  return {dir,
          dir / "rect" / "rect.json",
          dir / "disp.tif",
          dir / "height.tif",
          dir / cloud_name(plan),
          dir / "cloud.json",
          dir / "unit.json"};
}

// The unit's pair's place in the plan's pair list: the LAS cloud's pair_index.
int pair_index_of(const Plan& plan, const Unit& u) {
  const auto at =
      std::find(plan.pairs.begin(), plan.pairs.end(), std::array<int, 2>{u.left, u.right});
  return at == plan.pairs.end() ? 0 : static_cast<int>(at - plan.pairs.begin());
}

// A stage runs when asked to, when an earlier one ran, or when any of its outputs is missing.
bool stage_needed(Stage stage, const RunOptions& o, const std::vector<fs::path>& outputs,
                  bool earlier_ran) {
  if (o.force || earlier_ran || (o.from && *o.from <= stage)) return true;
  return std::any_of(outputs.begin(), outputs.end(),
                     [](const fs::path& p) { return !fs::exists(p); });
}

// The tile checks' test hook (rectify/rpc_rectify.hpp): DIASTEREO_TEST_TILE_SHIFT_PX=N shifts the
// first attempt of every tile by N px, "N:all" its retry too.
double test_shift_px(rectify::TileRange mode) {
  const char* hook = std::getenv("DIASTEREO_TEST_TILE_SHIFT_PX");
  if (!hook) return 0;
  const bool all = std::string(hook).find(":all") != std::string::npos;
  return mode == rectify::TileRange::Local || all ? std::atof(hook) : 0.0;
}

void rectify_unit(const Plan& plan, const Unit& u, const UnitPaths& p,
                  const rectify::PairSurvey& survey, rectify::TileRange mode,
                  const io::Provenance& provenance, const Execution& execution) {
  const Config& c = plan.config;
  rectify::RectifyJob job = pair_rectify_job(c, u.left, u.right);
  job.out_dir = p.rect.parent_path();
  job.survey = survey;
  job.tile_range = mode;
  job.test_disparity_shift_px = test_shift_px(mode);
  // The tile and its margin, inside the left image: beyond it there is nothing to match, and a
  // network fed with the black surround returns garbage there.
  const int m = c.tiles.margin;
  const io::RasterInfo info = io::raster_info(job.left);
  const int x0 = std::max(0, u.tile.x - m), y0 = std::max(0, u.tile.y - m);
  const int x1 = std::min(info.width, u.tile.x + u.tile.w + m);
  const int y1 = std::min(info.height, u.tile.y + u.tile.h + m);
  job.options.roi = Box{double(x0), double(y0), double(x1 - x0), double(y1 - y0)};
  job.options.extend_left = true;  // every tile pixel's match inside the canvas: no strip lost
  rectify::run_rpc_rectify(job, provenance, execution);
}

void match_unit(const Plan& plan, const UnitPaths& p, const io::Provenance& provenance,
                const Execution& execution) {
  const Config::Matcher& m = plan.config.matcher;
  if (m.method == "monster") {
    stereo::MonsterInferJob job = m.monster;
    job.input.rectification = p.rect;
    job.output = p.disparity;
    stereo::run_monster_infer(job, provenance, execution);
    return;
  }
  stereo::SgmMatchJob job;
  job.input.rectification = p.rect;
  job.output = p.disparity;
  job.options = m.sgm;
  job.options.confidence = false;  // no later stage reads it, and it is a sixth of the matching
  stereo::run_sgm_match(job, provenance, execution);
}

void triangulate_unit(const Plan& plan, const Unit& u, const UnitPaths& p,
                      const io::Provenance& provenance, const Execution& execution) {
  triangulate::TriangulateJob job;
  job.options = plan.config.triangulation.options;
  job.filter = plan.config.triangulation.filter;
  job.disparity = io::sidecar_path_for(p.disparity);
  job.output = p.heights;
  job.cloud = p.cloud;
  job.cloud_format = plan.config.point_cloud.format;
  job.pair_index = pair_index_of(plan, u);
  job.t_srs = "EPSG:" + std::to_string(plan.config.dsm.raster.t_srs_epsg);
  // Each unit owns the points of its own tile pixels (round(p) inside, edges included), so
  // neighbouring tiles neither overlap nor leave a gap: no seam, no double count.
  job.options.left_roi =
      Box{double(u.tile.x), double(u.tile.y), double(u.tile.w - 1), double(u.tile.h - 1)};
  job.allow_empty = true;  // the tile checks judge an empty tile, and retry it
  triangulate::run_triangulate(job, provenance, execution);
}

// The outputs an `ok` record vouches for, with their sizes and SHA-256: a file truncated or
// damaged after the record was written (disk trouble, a copy cut short) no longer matches, and
// the unit is recomputed instead of merged.
std::vector<std::string> vouched_outputs(const Plan& plan) {
  return {"disp.tif", "height.tif", cloud_name(plan), "cloud.json"};
}

json output_digests(const Plan& plan, const fs::path& dir) {
  json files = json::object();
  for (const std::string& name : vouched_outputs(plan))
    files[name] = {{"bytes", fs::file_size(dir / name)}, {"sha256", io::sha256_file(dir / name)}};
  return files;
}

bool outputs_match(const Plan& plan, const json& record, const fs::path& dir) {
  const json files = record.value("outputs", json::object());
  const std::vector<std::string> names = vouched_outputs(plan);
  if (!files.is_object() || files.size() != names.size()) return false;
  for (const std::string& name : names) {
    const fs::path file = dir / name;
    std::error_code error;
    const std::uintmax_t bytes = fs::file_size(file, error);
    if (error || !files.contains(name) || files[name].value("bytes", std::uintmax_t{0}) != bytes ||
        files[name].value("sha256", "") != io::sha256_file(file))
      return false;
  }
  return true;
}

void write_record(const Plan& plan, const Unit& u, const UnitPaths& p, const UnitReport& r,
                  const io::Provenance& provenance) {
  json doc = io::make_sidecar(kUnitKind, provenance, {{"plan_unit", u.index}}, {});
  doc["status"] = r.status;
  doc["error"] = r.error.empty() ? json(nullptr) : json(r.error);
  doc["fingerprint"] = unit_fingerprint(plan, u);
  doc["pair"] = {u.left, u.right};
  doc["tile"] = {u.tile.x, u.tile.y, u.tile.w, u.tile.h};
  doc["timings_s"] = r.timings_s;
  doc["checks"] = r.checks;
  doc["range_source"] = r.range_source.empty() ? json(nullptr) : json(r.range_source);
  doc["cloud"] = r.status == "ok" ? json("cloud.json") : json(nullptr);
  doc["outputs"] = r.status == "ok" ? output_digests(plan, p.dir) : json(nullptr);
  io::write_sidecar(p.record, doc);
}

}  // namespace

fs::path unit_folder(const Plan& plan, const Unit& unit) {
  return plan.config.output / unit.dir;
}

namespace {

// What the unit's record allows, read once (the file digests are the costly part).
struct RecordCheck {
  bool complete = false;  // an ok record of this very unit whose files still match it
  // Outputs of an earlier run may be reused stage by stage: the record is of this very unit
  // (after a config change everything is recomputed) and, when it says ok, its files are
  // intact (a damaged file may be any stage's, so none is trusted).
  bool reusable = false;
};

RecordCheck check_record(const Plan& plan, const Unit& unit, const UnitPaths& p) {
  if (!fs::exists(p.record)) return {};
  try {
    const json doc = io::read_sidecar(p.record, kUnitKind);
    if (doc.value("fingerprint", "") != unit_fingerprint(plan, unit)) return {};
    if (doc.value("status", "") != "ok") return {false, true};
    const bool intact = outputs_match(plan, doc, p.dir);
    return {intact, intact};
  } catch (const Error&) {
    return {};  // a damaged record: recompute
  }
}

}  // namespace

bool unit_complete(const Plan& plan, const Unit& unit) {
  return check_record(plan, unit, paths_of(plan, unit_folder(plan, unit))).complete;
}

UnitReport run_unit(const Plan& plan, int index, const RunOptions& options,
                    const io::Provenance& provenance, const Execution& execution) {
  if (index < 0 || index >= static_cast<int>(plan.units.size()))
    throw_usage_error("unit index ", index, " is not in the plan (0 to ", plan.units.size() - 1,
                      ")");
  const Unit& u = plan.units[index];
  UnitReport report{index, u.dir, "ok", "", 0, json::object(), json::object(), ""};
  const bool only_merge = options.from && *options.from == Stage::Merge;
  const UnitPaths p = paths_of(plan, unit_folder(plan, u));
  const RecordCheck record = check_record(plan, u, p);
  if (!options.force && (!options.from || only_merge) && record.complete) {
    report.status = "skipped";
    return report;
  }
  fs::create_directories(p.dir);
  RunOptions effective = options;
  if (!record.reusable) effective.force = true;
  std::error_code ignored;
  fs::remove(p.record, ignored);  // a crash from here on leaves no record that looks complete
  bool ran = false;
  auto stage = [&](Stage s, const std::vector<fs::path>& outputs, auto&& body) {
    if (!stage_needed(s, effective, outputs, ran)) return;
    const Clock::time_point t0 = Clock::now();
    body();
    report.timings_s[to_string(s)] = std::chrono::duration<double>(Clock::now() - t0).count();
    ran = true;
  };
  const auto stages = [&](rectify::TileRange mode, const rectify::PairSurvey& survey) {
    const fs::path rect_dir = p.rect.parent_path();
    stage(Stage::Rectify, {rect_dir / "left.tif", rect_dir / "right.tif", p.rect},
          [&] { rectify_unit(plan, u, p, survey, mode, provenance, execution); });
    stage(Stage::Match, {p.disparity, io::sidecar_path_for(p.disparity)},
          [&] { match_unit(plan, p, provenance, execution); });
    stage(Stage::Triangulate,
          {p.heights, io::sidecar_path_for(p.heights), p.cloud, p.cloud_sidecar},
          [&] { triangulate_unit(plan, u, p, provenance, execution); });
  };
  try {
    // A tile its reference image's masks cover has nothing to match: it fails as a tile does
    // (exit 5, the others go on), saying why, before any work.
    if (const std::string masked = fully_masked_tile(plan, u); !masked.empty()) {
      report.status = "failed";
      report.error = masked;
      report.exit_code = kExitPartial;
      write_record(plan, u, p, report, provenance);
      return report;
    }
    const rectify::PairSurvey survey =
        pair_survey(plan, survey_block(plan, u), provenance, execution);
    if (const std::string off = dem_disagreement(plan.config, survey, u.left, u.right);
        !off.empty()) {
      report.status = "failed";
      report.error = off;
      report.exit_code = kExitPartial;
      write_record(plan, u, p, report, provenance);
      return report;
    }
    stages(rectify::TileRange::Local, survey);
    TileCheck check = check_tile(p.dir, u.tile, survey.altitude_range);
    report.checks["first"] = check.to_json();
    if (!check.ok()) {
      // Once more with the pair's whole range, every stage recomputed.
      effective.force = true;
      ran = false;
      stages(rectify::TileRange::Pair, survey);
      check = check_tile(p.dir, u.tile, survey.altitude_range);
      report.checks["retry"] = check.to_json();
      if (!check.ok()) {
        report.status = "failed";
        report.error = "the tile fails its checks, also with the pair's whole altitude range: " +
                       check.summary();
        report.exit_code = kExitPartial;
      }
    }
    report.range_source = rectify::read_rectification(p.rect).rectification.range_source;
  } catch (const Error& e) {
    report.status = "failed";
    report.error = e.what();
    report.exit_code = exit_code(e.kind());
  } catch (const std::exception& e) {
    report.status = "failed";
    report.error = e.what();
    report.exit_code = kExitOther;
  }
  write_record(plan, u, p, report, provenance);
  return report;
}

}  // namespace diastereo::pipeline
