#pragma once
// Match files (docs/architecture.md §4): JSON that is its own sidecar, or CSV with a sidecar beside
// it (X.csv → X.json). Coordinates are full-image pixels, integers at pixel centres.
//
// JSON: {"schema": "diastereo.matches", "schema_version": 1, ...provenance, "inputs", "params",
//        "left": path, "right": path, "method": ..., "stats": {...}, "count": n,
//        "matches": [[x_left, y_left, x_right, y_right, score], ...]}
// CSV:  header x_left,y_left,x_right,y_right,score, one match per line; the sidecar has the
//       same fields without "matches" and with "matches_file".
// Image paths are stored relative to the file's folder. Numbers are written in their shortest
// form that reads back bit-identical.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "diastereo/io/sidecar.hpp"
#include "diastereo/match/types.hpp"

namespace diastereo::match {

enum class MatchFormat { Json, Csv };

// .csv (any case) → Csv, anything else → Json.
MatchFormat match_format_for(const std::filesystem::path& path);

struct MatchSet {
  std::filesystem::path left, right;  // the images; empty when a bare CSV does not say
  std::string method;                 // "sift", "akaze", "disk-lightglue", ...; may be empty
  Matches matches;
};

// What goes into the file besides the matches: provenance, params and stats of the run.
struct MatchFileInfo {
  io::Provenance provenance;
  nlohmann::json params = nlohmann::json::object();
  nlohmann::json stats = nlohmann::json::object();
};

// Writes atomically in the format of the extension (CSV: data first, then its sidecar).
// Error(Runtime) for a non-finite coordinate or score.
void write_matches(const std::filesystem::path& path, const MatchSet& set,
                   const MatchFileInfo& info);

// Reads and validates either format. Error(Input) naming the file and the field (JSON pointer,
// or CSV line and column) for anything that is not a complete, finite match list.
MatchSet read_matches(const std::filesystem::path& path);

}  // namespace diastereo::match
