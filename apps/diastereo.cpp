// diastereo: the whole pipeline from one JSON config (docs/config.md) — locally (`run`), or as
// independent units for a scheduler (`plan`, `run-unit`, `merge`; scripts/slurm/submit.sh).

#include "diastereo/pipeline/diastereo.hpp"

#include <cstdlib>
#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/report.hpp"
#include "diastereo/pipeline/survey.hpp"

namespace {

using namespace diastereo;
namespace fs = std::filesystem;

struct Options {
  std::string config, plan, out, from, dem, dem_vertical;
  int index = -1;
  bool force = false, partial = false;
};

pipeline::RunOptions run_options(const Options& opt) {
  pipeline::RunOptions o;
  o.force = opt.force;
  if (!opt.from.empty()) o.from = pipeline::parse_stage(opt.from);
  return o;
}

int report_failures(const std::vector<int>& failed, const pipeline::Plan* plan) {
  if (failed.empty()) return 0;
  std::cerr << "error: " << failed.size() << " unit(s) failed:";
  for (int i : failed) std::cerr << ' ' << i << (plan ? " (" + plan->units[i].dir + ")" : "");
  std::cerr << "; see run.json and each unit's unit.json; rerun to retry only them\n";
  return kExitPartial;
}

// The failures' first messages, so that the cause is on the terminal and not only in unit.json;
// the status is the report's (pipeline::RunReport::exit_code).
int run_failures(const pipeline::RunReport& report) {
  for (const std::string& f : report.height_failures) std::cerr << "error: " << f << '\n';
  const std::vector<int> failed = report.failed();
  if (failed.empty()) return report.exit_code();
  std::size_t shown = 0;
  for (const pipeline::UnitReport& u : report.units)
    if (u.status == "failed" && shown++ < 3)
      std::cerr << "error: unit " << u.index << " (" << u.dir << "): " << u.error << '\n';
  if (failed.size() < report.units.size() || report.units.size() > 1)
    report_failures(failed, nullptr);
  return report.exit_code();
}

// The config with the command line's overrides: output folder, reference DEM and its datum.
pipeline::Config read_config_with_overrides(const Options& opt) {
  pipeline::Config config = pipeline::read_config(opt.config);
  if (!opt.out.empty()) config.output = fs::absolute(opt.out);
  if (!opt.dem.empty()) config.dem.file = fs::absolute(opt.dem);
  if (!opt.dem_vertical.empty()) {
    io::check_dem_vertical(opt.dem_vertical, "--dem-vertical");
    config.dem.vertical = opt.dem_vertical;
  }
  if (config.dem.empty() && !opt.dem_vertical.empty())
    throw_usage_error("--dem-vertical needs a DEM (--dem or the config's \"dem\")");
  return config;
}

int run(const Options& opt, const cli::Context& ctx) {
  const auto progress = ctx.progress("diastereo");
  const pipeline::Config config = read_config_with_overrides(opt);
  const pipeline::RunReport report = pipeline::run_pipeline(
      config, run_options(opt), ctx.provenance(), ctx.execution(progress.get()));
  int skipped = 0;
  for (const pipeline::UnitReport& u : report.units) skipped += u.status == "skipped";
  if (!ctx.quiet())
    std::cerr << report.units.size() << " units (" << skipped << " reused), DSM "
              << (report.merge.dsm.is_null() ? std::string("not written")
                                             : (config.output / "dsm.tif").string())
              << '\n';
  return run_failures(report);
}

int plan(const Options& opt, const cli::Context& ctx) {
  const pipeline::Config config = read_config_with_overrides(opt);
  if (const std::string w = pipeline::check_dem_covers(config); !w.empty())
    std::cerr << "warning: " << w << '\n';
  // Bundle adjustment runs here, once, so that every array task reads the corrected RPCs.
  const pipeline::Plan plan = pipeline::make_plan(
      pipeline::with_bundle_adjustment(config, opt.force, ctx.provenance(), ctx.execution()));
  const fs::path path = opt.plan.empty() ? config.output / "plan.json" : fs::path(opt.plan);
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  pipeline::write_plan(path, plan, ctx.provenance());
  std::cout << plan.units.size() << '\n';  // what a submission script needs: the array size
  if (!ctx.quiet())
    std::cerr << plan.units.size() << " units over " << plan.pairs.size() << " pair(s) in "
              << path.string() << '\n';
  return 0;
}

int run_unit(const Options& opt, const cli::Context& ctx) {
  int index = opt.index;
  if (index < 0) {
    const char* array_id = std::getenv("SLURM_ARRAY_TASK_ID");
    if (!array_id) throw_usage_error("run-unit needs --index I (or SLURM_ARRAY_TASK_ID)");
    index = std::atoi(array_id);
  }
  const pipeline::Plan plan = pipeline::read_plan(opt.plan);
  const pipeline::UnitReport r =
      pipeline::run_unit(plan, index, run_options(opt), ctx.provenance(), ctx.execution());
  if (r.status == "failed") {
    std::cerr << "error: unit " << index << " (" << r.dir << "): " << r.error << '\n';
    return r.exit_code ? r.exit_code : kExitOther;
  }
  if (!ctx.quiet()) std::cerr << "unit " << index << " (" << r.dir << "): " << r.status << '\n';
  return 0;
}

int survey(const Options& opt, const cli::Context& ctx) {
  const pipeline::Plan plan = pipeline::read_plan(opt.plan);
  const nlohmann::json surveys =
      pipeline::survey_plan(plan, opt.force, ctx.provenance(), ctx.execution());
  if (!ctx.quiet())
    for (const nlohmann::json& s : surveys)
      std::cerr << "pair " << s["pair"][0] << "-" << s["pair"][1] << ": " << s["matches_kept"]
                << " matches, altitude " << s["altitude_range"][0] << " to "
                << s["altitude_range"][1] << " m (" << s["range_source"].get<std::string>() << "), "
                << s["file"].get<std::string>() << '\n';
  return 0;
}

int merge(const Options& opt, const cli::Context& ctx) {
  const auto progress = ctx.progress("merge");
  const pipeline::Plan plan = pipeline::read_plan(opt.plan);
  const pipeline::MergeReport r =
      pipeline::merge_plan(plan, opt.partial, ctx.provenance(), ctx.execution(progress.get()));
  if (r.dsm.is_null()) {
    std::cerr << "error: merge: " << r.missing.size() << " of " << plan.units.size()
              << " units are not complete: " << pipeline::list_units(plan, r.missing)
              << "; run them (diastereo run-unit PLAN --index I) or merge with --partial\n";
    return kExitPartial;
  }
  if (!ctx.quiet()) std::cerr << "DSM " << (plan.config.output / "dsm.tif").string() << '\n';
  try {  // for reading the run, not part of its result (as in `run`)
    pipeline::write_report(plan.config.output);
  } catch (const Error& e) {
    std::cerr << "warning: report.html not written: " << e.what() << '\n';
  }
  return r.missing.empty() ? 0 : report_failures(r.missing, &plan);
}

int report(const Options& opt, const cli::Context& ctx) {
  pipeline::write_report(opt.out);
  if (!ctx.quiet())
    std::cerr << (fs::path(opt.out) / pipeline::kReportFile).string()
              << (fs::exists(fs::path(opt.out) / pipeline::kStacItemFile)
                      ? std::string(", ") + pipeline::kStacItemFile
                      : std::string(" (no DSM: no STAC item)"))
              << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"diastereo",
       "Runs the whole stereo pipeline from a JSON config (docs/config.md): per pair and tile, "
       "rpc-rectify, sgm-match or monster-infer, and triangulate, each unit in its own folder "
       "under the output folder; then rasterize-dsm and the fusion of the pairs into dsm.tif. "
       "A rerun reuses the complete units (--force recomputes, --from STAGE restarts a stage). "
       "Exit code 5 when some units failed (listed, and the others still done). For batch "
       "systems: `plan` lists the units, `run-unit` runs one (SLURM_ARRAY_TASK_ID when --index "
       "is not given), `survey` makes the pairs' surveys the units share, `merge` makes the DSM "
       "once they are done. `report` makes report.html and dsm.stac.json again.",
       "diastereo run config.json\n"
       "  diastereo plan config.json -o out/plan.json && diastereo run-unit out/plan.json "
       "--index 0 && diastereo merge out/plan.json"});
  Options opt;
  CLI::App& app = tool.app();
  app.require_subcommand(1);
  app.fallthrough();  // --quiet, --threads after the subcommand too
  CLI::App* run_cmd = app.add_subcommand("run", "Plan, run every unit, merge");
  run_cmd->add_option("CONFIG", opt.config, "Pipeline config (JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  run_cmd->add_option("-o,--out", opt.out, "Output folder (overrides the config's)");
  CLI::App* plan_cmd = app.add_subcommand("plan", "Write the list of units (prints their count)");
  plan_cmd->add_option("CONFIG", opt.config, "Pipeline config (JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  plan_cmd->add_option("-o,--plan", opt.plan, "Plan file (default: <output>/plan.json)");
  plan_cmd->add_option("--out-dir", opt.out, "Output folder (overrides the config's)");
  CLI::App* unit_cmd = app.add_subcommand("run-unit", "Run one unit of a plan");
  unit_cmd->add_option("PLAN", opt.plan, "plan.json")->required()->check(CLI::ExistingFile);
  unit_cmd->add_option("--index", opt.index, "Unit index (default: SLURM_ARRAY_TASK_ID)");
  CLI::App* survey_cmd =
      app.add_subcommand("survey", "Survey every pair of a plan (before its units run)");
  survey_cmd->add_option("PLAN", opt.plan, "plan.json")->required()->check(CLI::ExistingFile);
  survey_cmd->add_flag("--force", opt.force, "Survey again even where survey.json is current");
  CLI::App* merge_cmd = app.add_subcommand("merge", "Rasterize and fuse the units of a plan");
  merge_cmd->add_option("PLAN", opt.plan, "plan.json")->required()->check(CLI::ExistingFile);
  merge_cmd->add_flag("--partial", opt.partial, "Merge the complete units even if some are not");
  CLI::App* report_cmd = app.add_subcommand(
      "report", "Make report.html and dsm.stac.json of an output folder again (docs/report.md)");
  report_cmd->add_option("OUT", opt.out, "Output folder of a run (holds run.json)")->required();
  for (CLI::App* cmd : {run_cmd, plan_cmd}) {
    cmd->add_option("--dem", opt.dem, "Reference DEM (overrides the config's \"dem\")")
        ->check(CLI::ExistingFile);
    cmd->add_option("--dem-vertical", opt.dem_vertical,
                    std::string("The DEM's vertical datum (overrides \"dem_vertical\"): ") +
                        io::kDemVerticalNames);
  }
  for (CLI::App* cmd : {run_cmd, unit_cmd}) {
    cmd->add_flag("--force", opt.force, "Recompute complete units too");
    std::string stages;
    for (const std::string& name : pipeline::stage_names())
      stages += (stages.empty() ? "" : ", ") + name;
    cmd->add_option("--from", opt.from, "Recompute from this stage: " + stages)
        ->check(CLI::IsMember(pipeline::stage_names()));
  }
  return tool.run(argc, argv, [&](const cli::Context& ctx) {
    if (run_cmd->parsed()) return run(opt, ctx);
    if (plan_cmd->parsed()) return plan(opt, ctx);
    if (unit_cmd->parsed()) return run_unit(opt, ctx);
    if (survey_cmd->parsed()) return survey(opt, ctx);
    if (report_cmd->parsed()) return report(opt, ctx);
    return merge(opt, ctx);
  });
}
