#include "report_folder.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/pipeline/diastereo.hpp"

namespace diastereo::pipeline::report_detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A sidecar that may be missing or damaged: the report says what it has, and a unit without a
// readable record is "not run".
json read_if_readable(const fs::path& path, const std::string& kind) {
  if (!fs::exists(path)) return nullptr;
  try {
    return io::read_sidecar(path, kind);
  } catch (const Error&) {
    return nullptr;
  }
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

std::string text_or_empty(const json& doc, const char* key) {
  return doc.is_object() && doc.contains(key) && doc[key].is_string() ? doc[key].get<std::string>()
                                                                      : "";
}

// [x, y, w, h] as plan.json and unit.json write it; an empty tile for anything else.
TileBox tile_of(const json& t) {
  if (!t.is_array() || t.size() != 4 ||
      !std::all_of(t.begin(), t.end(), [](const json& v) { return v.is_number_integer(); }))
    return {};
  return {t[0].get<int>(), t[1].get<int>(), t[2].get<int>(), t[3].get<int>()};
}

// The plan's units (plan.json), or run.json's without a plan: their tiles are then the records'.
std::vector<ReportUnit> listed_units(const json& plan, const json& run) {
  std::vector<ReportUnit> units;
  const json list = plan.is_object()  ? plan.value("units", json::array())
                    : run.is_object() ? run.value("units", json::array())
                                      : json::array();
  for (const json& u : list) {
    ReportUnit r;
    r.index = u.value("index", static_cast<int>(units.size()));
    r.dir = u.value("dir", "");
    r.left = u.value("left", 0);
    r.right = u.value("right", 0);
    r.tile = tile_of(u.value("tile", json()));
    units.push_back(r);
  }
  return units;
}

// run.json's entry for the unit, when run.json is of this very plan (a stale one from an earlier
// `run` beside a batch run's plan describes other units).
json run_entry(const json& run, const ReportUnit& u) {
  if (!run.is_object() || !run.contains("units")) return nullptr;
  const json& units = run["units"];
  if (u.index < 0 || u.index >= static_cast<int>(units.size())) return nullptr;
  const json& entry = units[u.index];
  return entry.value("dir", "") == u.dir ? entry : json(nullptr);
}

std::string first_failures(const json& checks) {
  std::string text;
  if (!checks.is_object() || !checks.contains("first")) return text;
  for (const json& f : checks["first"].value("failures", json::array()))
    if (f.is_string()) text += (text.empty() ? "" : "; ") + f.get<std::string>();
  return text;
}

double summed_seconds(const json& timings) {
  double total = 0;
  if (timings.is_object())
    for (const auto& [stage, seconds] : timings.items())
      if (seconds.is_number()) total += seconds.get<double>();
  return total;
}

// Status, error, retry and range source: from run.json when it has the unit, else the record.
void fill_outcome(ReportUnit& u, const json& entry, const json& record) {
  const json& from = entry.is_object() ? entry : record;
  const std::string status = text_or_empty(from, "status");
  const json& outcome = status == "skipped" || !entry.is_object() ? record : entry;
  const json checks = outcome.is_object() ? outcome.value("checks", json::object()) : json();
  if (status == "skipped")
    u.status = TileStatus::Reused;
  else if (status == "failed")
    u.status = TileStatus::Failed;
  else if (status == "ok")
    u.status =
        checks.is_object() && checks.contains("retry") ? TileStatus::Retried : TileStatus::Ok;
  u.error = text_or_empty(from, "error");
  u.range_source = text_or_empty(outcome, "range_source");
  if (checks.is_object() && checks.contains("retry")) u.retry_reason = first_failures(checks);
  if (from.is_object() && status != "skipped")
    u.seconds = summed_seconds(from.value("timings_s", json()));
  if (record.is_object() && u.tile.w == 0) u.tile = tile_of(record.value("tile", json()));
  const json pair = record.is_object() ? record.value("pair", json()) : json();
  if (!entry.is_object() && pair.is_array() && pair.size() == 2 && pair[0].is_number_integer() &&
      pair[1].is_number_integer())
    u.left = pair[0].get<int>(), u.right = pair[1].get<int>();
}

// The left image's size (a header read) frames the map; the tiles' extent when it is gone.
std::array<int, 2> pair_extent(const json& config, int left, const std::vector<ReportUnit>& units,
                               int right) {
  try {
    const json& images = config.at("images");
    const io::RasterInfo info = io::raster_info(images.at(left).at("image").get<std::string>());
    return {info.width, info.height};
  } catch (const std::exception&) {
    std::array<int, 2> extent{1, 1};
    for (const ReportUnit& u : units)
      if (u.left == left && u.right == right)
        extent = {std::max(extent[0], u.tile.x + u.tile.w),
                  std::max(extent[1], u.tile.y + u.tile.h)};
    return extent;
  }
}

std::vector<ReportPair> pairs_of(const json& config, const std::vector<ReportUnit>& units) {
  std::vector<ReportPair> pairs;
  for (const ReportUnit& u : units) {
    const bool known = std::any_of(pairs.begin(), pairs.end(), [&](const ReportPair& p) {
      return p.left == u.left && p.right == u.right;
    });
    if (!known) pairs.push_back({u.left, u.right, pair_extent(config, u.left, units, u.right)});
  }
  return pairs;
}

}  // namespace

const char* to_string(TileStatus status) {
  switch (status) {
    case TileStatus::Ok: return "ok";
    case TileStatus::Retried: return "retried";
    case TileStatus::Failed: return "failed";
    case TileStatus::Reused: return "reused";
    case TileStatus::NotRun: return "not run";
  }
  return "?";
}

RunFolder read_run_folder(const fs::path& dir) {
  RunFolder f;
  f.dir = dir;
  fs::path normal = fs::absolute(dir).lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();
  f.name = normal.filename().string();
  const bool has_run = fs::exists(dir / "run.json"), has_plan = fs::exists(dir / "plan.json");
  if (!has_run && !has_plan)
    throw_input_error(dir.string(),
                      ": no run.json (nor plan.json) in this folder: not the output folder of a "
                      "diastereo run");
  if (has_run) f.run = io::read_sidecar(dir / "run.json", kRunKind);
  const json plan = has_plan ? read_if_readable(dir / "plan.json", kPlanKind) : json(nullptr);
  f.config = f.run.is_object()  ? f.run.value("params", json::object())
             : plan.is_object() ? plan.value("config", json::object())
                                : json::object();
  f.units = listed_units(plan, f.run);
  for (ReportUnit& u : f.units)
    fill_outcome(u, run_entry(f.run, u), read_if_readable(dir / u.dir / "unit.json", kUnitKind));
  f.pairs = pairs_of(f.config, f.units);
  const bool run_says_no_dsm = f.run.is_object() && f.run.value("dsm", json()).is_null();
  if (!run_says_no_dsm && fs::exists(dir / "dsm.tif"))
    f.dsm = read_if_readable(dir / "dsm.json", dsm::kDsmKind);
  if (!f.dsm.is_null() && fs::exists(dir / "dsm.png"))
    f.quicklook_png = read_bytes(dir / "dsm.png");
  return f;
}

}  // namespace diastereo::pipeline::report_detail
