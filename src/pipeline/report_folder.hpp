#pragma once
// What a run report is made of, read from an output folder alone (docs/report.md): run.json when
// the folder was made by `diastereo run`, else plan.json and the units' records (a batch run's
// `diastereo merge`), the DSM's sidecar and quicklook. Internal to src/pipeline/report_*.cpp.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace diastereo::pipeline::report_detail {

// How a unit ended, as the tile map colours it.
enum class TileStatus { Ok, Retried, Failed, Reused, NotRun };
const char* to_string(TileStatus status);  // "ok", "retried", "failed", "reused", "not run"

// A unit's tile in its pair's left image pixels (plan.hpp's Tile, without the config's headers).
struct TileBox {
  int x = 0, y = 0, w = 0, h = 0;
};

struct ReportUnit {
  int index = 0;
  int left = 0, right = 0;
  TileBox tile;
  std::string dir;
  TileStatus status = TileStatus::NotRun;
  std::string error;         // why it failed
  std::string retry_reason;  // why its first attempt was refused (the first checks' failures)
  std::string range_source;  // where its altitude range came from
  double seconds = 0;        // its stages' time in this run
};

struct ReportPair {
  int left = 0, right = 0;
  std::array<int, 2> extent{0, 0};  // the left image's size, else the tiles' extent
};

struct RunFolder {
  std::filesystem::path dir;
  std::string name;       // the folder's own name ("out" for runs/out/)
  nlohmann::json run;     // run.json, null when the folder has none
  nlohmann::json config;  // the resolved config (run.json's params or plan.json's config)
  std::vector<ReportPair> pairs;
  std::vector<ReportUnit> units;
  nlohmann::json dsm;         // dsm.json when the run wrote a DSM, else null
  std::string quicklook_png;  // dsm.png's bytes, empty without one
};

// Error(Input) when `dir` holds neither run.json nor plan.json; any other file may be missing.
RunFolder read_run_folder(const std::filesystem::path& dir);

}  // namespace diastereo::pipeline::report_detail
