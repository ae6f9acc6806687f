#pragma once
// Running a plan: one unit (rectify → match → triangulate in its own folder), the merge
// (rasterize every unit's cloud, fuse the pairs), and the whole run (units in a thread pool,
// then the merge, with a run log). The executables `diastereo run | run-unit | merge` are thin
// shells over these.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/pipeline/plan.hpp"

namespace diastereo::pipeline {

inline constexpr const char* kUnitKind = "unit";
inline constexpr const char* kRunKind = "run";

enum class Stage { Rectify = 0, Match = 1, Triangulate = 2, Merge = 3 };

// The stages in run order with their names: the one list that parse_stage, to_string and the
// command line's --from use. A new stage is added here and in the unit's stage calls
// (src/pipeline/unit.cpp), nowhere else.
struct StageName {
  Stage stage;
  const char* name;
};
inline constexpr std::array<StageName, 4> kStages = {{{Stage::Rectify, "rectify"},
                                                      {Stage::Match, "match"},
                                                      {Stage::Triangulate, "triangulate"},
                                                      {Stage::Merge, "merge"}}};
std::vector<std::string> stage_names();      // in run order
Stage parse_stage(const std::string& name);  // Error(Usage) naming the stages otherwise
const char* to_string(Stage stage);

struct RunOptions {
  bool force = false;         // recompute every unit and stage
  std::optional<Stage> from;  // recompute this stage and the later ones
};

struct UnitReport {
  int index = 0;
  std::string dir;
  std::string status;  // "ok", "skipped" (complete from an earlier run) or "failed"
  std::string error;   // when failed
  int exit_code = 0;   // of the error (docs/architecture.md §7)
  nlohmann::json timings_s = nlohmann::json::object();  // per stage run
  // The tile checks (guard.hpp): "first", and "retry" when the first failed.
  nlohmann::json checks = nlohmann::json::object();
  std::string range_source;  // where the tile's altitude range came from (rect.json)
};

// The unit's folder, and whether its outputs are complete and belong to this plan.
std::filesystem::path unit_folder(const Plan& plan, const Unit& unit);
bool unit_complete(const Plan& plan, const Unit& unit);

// With config.bundle_adjust, the images' RPCs corrected so that they agree
// (bundle/bundle_adjust.hpp), in <output>/bundle and reused while its bundle.json matches the job
// (unless `recompute`). Returns the config whose images read the corrected RPC sidecars,
// bundle_adjust then false (the correction is in the files, so a rerun of the resolved config does
// not add it twice); `report` gets bundle.json. Without bundle_adjust: the config as it is.
Config with_bundle_adjustment(const Config& config, bool recompute,
                              const io::Provenance& provenance, const Execution& execution,
                              nlohmann::json* report = nullptr);

// Runs one unit (never throws for the unit's own failure: the report says it, and unit.json in
// its folder too). Writes unit.json last.
UnitReport run_unit(const Plan& plan, int index, const RunOptions& options,
                    const io::Provenance& provenance, const Execution& execution = {});

struct MergeReport {
  std::vector<int> missing;               // units without complete outputs
  nlohmann::json dsm;                     // the dsm sidecar, null when no DSM was written
  std::vector<std::array<int, 2>> pairs;  // the pairs merged, in the sidecar's group order
};

// Rasterizes and fuses the complete units into <output>/dsm.tif. With missing units it writes
// nothing (dsm stays null; the caller lists them) unless `partial`; then it merges what is there.
// Error(Input) when no unit at all is complete.
MergeReport merge_plan(const Plan& plan, bool partial, const io::Provenance& provenance,
                       const Execution& execution = {});

// "3 (pairs/00_01/tile_...), 5 (...)": the units for a message, at most 20.
std::string list_units(const Plan& plan, const std::vector<int>& indices);

struct RunReport {
  std::vector<UnitReport> units;
  MergeReport merge;
  // Pairs whose heights are known to be off the DEM by more than its tolerance and that nothing
  // anchored (run.json absolute_height.failures): the DSM is written, its level is not to be
  // trusted there, and the run exits 5.
  std::vector<std::string> height_failures;
  std::vector<int> failed() const;
  // The run's exit status (docs/architecture.md §7): 0 when every unit succeeded; a run whose
  // every unit failed for one kind of reason (a single unit, or all with the same code) is that
  // reason's code; otherwise kExitPartial.
  int exit_code() const;
};

// Plans (writing plan.json and config.resolved.json), runs the units `config.parallel_units`
// at a time, merges, and writes run.json (version, command line, config, per-unit status and
// timings, peak memory). Unit failures are reported, not thrown.
RunReport run_pipeline(const Config& config, const RunOptions& options,
                       const io::Provenance& provenance, const Execution& execution = {});

}  // namespace diastereo::pipeline
