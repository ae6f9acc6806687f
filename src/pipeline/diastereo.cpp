#include "diastereo/pipeline/diastereo.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <mutex>
#include <thread>

#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/images.hpp"
#include "diastereo/pipeline/report.hpp"
#include "diastereo/pipeline/survey.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

double peak_memory_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux reports kilobytes
}

json unit_json(const UnitReport& r) {
  return {{"index", r.index},
          {"dir", r.dir},
          {"status", r.status},
          {"error", r.error.empty() ? json(nullptr) : json(r.error)},
          {"timings_s", r.timings_s},
          {"range_source", r.range_source.empty() ? json(nullptr) : json(r.range_source)},
          {"checks", r.checks}};
}

// How many units took their range from where, and how many needed the retry: the figures a
// user looks at first when a DSM is off.
json range_summary(const std::vector<UnitReport>& units) {
  json sources = json::object();
  int retried = 0;
  for (const UnitReport& r : units) {
    if (!r.range_source.empty()) sources[r.range_source] = sources.value(r.range_source, 0) + 1;
    retried += r.checks.contains("retry");
  }
  return {{"range_sources", sources}, {"retried", retried}};
}

// The shifts and residuals of bundle.json, for run.json (null without bundle adjustment).
json bundle_summary(const json& report) {
  if (report.is_null()) return nullptr;
  // Skipped (on by default, too few tie points): the reason, and nothing was corrected.
  if (report.contains("skipped")) return {{"skipped", report.at("skipped")}};
  json images = json::array();
  for (const json& image : report.at("images"))
    images.push_back({{"rpc", "bundle/" + image.at("rpc").get<std::string>()},
                      {"dx_px", image.at("dx_px")},
                      {"dy_px", image.at("dy_px")},
                      {"observations", image.at("observations")}});
  return {{"report", "bundle/bundle.json"},
          {"images", images},
          {"tracks", report.at("tracks")},
          {"rms_before_px", report.at("rms_before_px")},
          {"rms_after_px", report.at("rms_after_px")}};
}

json stage_totals(const std::vector<UnitReport>& units) {
  json totals = json::object();
  for (const UnitReport& r : units)
    for (const auto& [stage, seconds] : r.timings_s.items())
      totals[stage] = totals.value(stage, 0.0) + seconds.get<double>();
  return totals;
}

// Units `parallel` at a time, each with its share of the threads. Results are per unit, so the
// order they finish in changes nothing.
std::vector<UnitReport> run_units(const Plan& plan, const RunOptions& options,
                                  const io::Provenance& provenance, const Execution& execution) {
  const int n = static_cast<int>(plan.units.size());
  const int parallel = std::max(1, std::min(plan.config.parallel_units, n));
  const int threads = std::max(1, execution.resolved_threads() / parallel);
  std::vector<UnitReport> reports(n);
  std::atomic<int> next{0}, done{0};
  std::mutex progress_lock;
  Progress& progress = execution.progress_sink();
  auto worker = [&] {
    NullProgress quiet;
    for (int i = next++; i < n; i = next++) {
      reports[i] = run_unit(plan, i, options, provenance, Execution{threads, &quiet});
      // Failures are the caller's to print (the report holds them): once, with the summary.
      const std::lock_guard<std::mutex> lock(progress_lock);
      progress.update(double(++done) / n, reports[i].dir);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < parallel; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return reports;
}

}  // namespace

std::vector<std::string> stage_names() {
  std::vector<std::string> names;
  for (const StageName& s : kStages) names.emplace_back(s.name);
  return names;
}

Stage parse_stage(const std::string& name) {
  for (const StageName& s : kStages)
    if (name == s.name) return s.stage;
  std::string list;
  for (const StageName& s : kStages) list += (list.empty() ? "" : ", ") + std::string(s.name);
  throw_usage_error("unknown stage '", name, "': expected one of ", list);
}

const char* to_string(Stage stage) {
  for (const StageName& s : kStages)
    if (s.stage == stage) return s.name;
  return "?";
}

std::vector<int> RunReport::failed() const {
  std::vector<int> out;
  for (const UnitReport& u : units)
    if (u.status == "failed") out.push_back(u.index);
  return out;
}

int RunReport::exit_code() const {
  const std::vector<int> failures = failed();
  if (failures.empty()) return height_failures.empty() ? 0 : kExitPartial;
  int code = -1;
  bool one_code = true;
  for (const UnitReport& u : units) {
    if (u.status != "failed") continue;
    one_code = one_code && (code < 0 || code == u.exit_code);
    code = u.exit_code;
  }
  const bool all_failed = failures.size() == units.size();
  if (all_failed && (units.size() == 1 || one_code) && code > 0) return code;
  return kExitPartial;
}

RunReport run_pipeline(const Config& config, const RunOptions& options,
                       const io::Provenance& provenance, const Execution& execution) {
  const Clock::time_point start = Clock::now();
  std::error_code error;
  fs::create_directories(config.output, error);
  if (error || !fs::is_directory(config.output))
    throw_runtime_error(config.source.empty() ? std::string("config") : config.source,
                        ": /output: cannot create the folder ", config.output.string(), " (",
                        error ? error.message() : std::string("a file is in the way"),
                        "); give a folder this user can write");
  // A DEM that cannot serve stops the run before any work (exit 3), not inside a unit.
  if (const std::string w = check_dem_covers(config); !w.empty())
    std::cerr << "warning: " << w << '\n';
  const Clock::time_point bundle_start = Clock::now();
  json bundle_report = nullptr;
  const Plan plan = make_plan(with_bundle_adjustment(
      config, options.force || (options.from && *options.from == Stage::Rectify), provenance,
      execution, &bundle_report));
  const double bundle_s = std::chrono::duration<double>(Clock::now() - bundle_start).count();
  write_plan(config.output / "plan.json", plan, provenance);
  json resolved = to_json(plan.config);
  io::write_sidecar(config.output / "config.resolved.json", resolved);

  if (const std::string w = unchecked_heights_warning(plan.config); !w.empty())
    std::cerr << "warning: " << w << '\n';
  if (const std::string w = io::dem_datum_warning(plan.config.dem); !w.empty())
    std::cerr << "warning: " << w << '\n';
  RunReport report;
  const Clock::time_point survey_start = Clock::now();
  const bool resurvey = options.force || (options.from && *options.from == Stage::Rectify);
  const json surveys = survey_plan(plan, resurvey, provenance, execution);
  const double survey_s = std::chrono::duration<double>(Clock::now() - survey_start).count();
  const Clock::time_point units_start = Clock::now();
  report.units = run_units(plan, options, provenance, execution);
  const double units_s = std::chrono::duration<double>(Clock::now() - units_start).count();
  const Clock::time_point merge_start = Clock::now();
  std::string merge_error;
  try {
    report.merge = merge_plan(plan, true, provenance, execution);
  } catch (const Error& e) {
    merge_error = e.what();
  }
  const double merge_s = std::chrono::duration<double>(Clock::now() - merge_start).count();

  json doc = io::make_sidecar(kRunKind, provenance, {{"config", config.source}}, resolved);
  json units = json::array();
  for (const UnitReport& u : report.units) units.push_back(unit_json(u));
  doc["bundle_adjustment"] = bundle_summary(bundle_report);
  doc["surveys"] = surveys;
  doc["absolute_height"] = absolute_height(plan, surveys, report.merge);
  for (const json& f : doc["absolute_height"].value("failures", json::array()))
    report.height_failures.push_back(f.get<std::string>());
  if (const json& w = doc["absolute_height"]["warning"]; w.is_string())
    std::cerr << "warning: " << w.get<std::string>() << '\n';
  doc["units"] = units;
  doc["tiles"] = range_summary(report.units);
  doc["failed"] = report.failed();
  doc["masks"] = mask_summary(plan.config);
  doc["dsm"] = report.merge.dsm.is_null() ? json(nullptr) : json("dsm.tif");
  // The pairs' agreement before and after height registration (dsm.json has the offsets too):
  // the first thing to read when several pairs disagree.
  doc["pair_agreement"] = report.merge.dsm.is_object() && report.merge.dsm.contains("registration")
                              ? report.merge.dsm["registration"]
                              : json(nullptr);
  doc["merge_error"] = merge_error.empty() ? json(nullptr) : json(merge_error);
  doc["timings_s"] = {{"bundle_adjustment", bundle_s},
                      {"survey", survey_s},
                      {"units", units_s},
                      {"stages_summed_over_units", stage_totals(report.units)},
                      {"merge", merge_s},
                      {"total", std::chrono::duration<double>(Clock::now() - start).count()}};
  doc["peak_memory_mib"] = peak_memory_mib();
  io::write_sidecar(config.output / "run.json", doc);
  // The report is for reading the run, not part of its result: a failure to write it is said,
  // and the run's status stays the units' (docs/report.md).
  try {
    write_report(config.output);
  } catch (const Error& e) {
    std::cerr << "warning: report.html not written: " << e.what() << '\n';
  }
  if (!merge_error.empty() && report.failed().empty()) throw_input_error(merge_error);
  return report;
}

}  // namespace diastereo::pipeline
