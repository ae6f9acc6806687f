#pragma once
// The units of work of a pipeline run (docs/architecture.md §6): one per (pair × tile), each with
// its own folder, independent of the others, so that a scheduler (a thread pool, a Slurm job
// array) can run them in any order and a rerun can skip the complete ones. plan.json holds the
// resolved config and the units.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "diastereo/io/sidecar.hpp"
#include "diastereo/pipeline/config.hpp"

namespace diastereo::pipeline {

inline constexpr const char* kPlanKind = "plan";

struct Tile {
  int x = 0, y = 0, w = 0, h = 0;  // in the pair's left image pixels; tiles do not overlap
};

struct Unit {
  int index = 0;
  int left = 0, right = 0;  // image indices
  Tile tile;                // the part of the left image whose points this unit owns
  std::string dir;          // relative to the output folder
};

struct Plan {
  Config config;
  std::vector<std::array<int, 2>> pairs;
  std::vector<Unit> units;
};

// s2p's tiling of a w×h region (docs/design/s2p-behaviour.md §1.2): n = round(w / min(w, size))
// tiles of ceil(w / n) px across, the last one shorter; the same down.
std::vector<Tile> tile_region(const Tile& region, int size);

// The pairs the config asks for, in a stable order.
std::vector<std::array<int, 2>> select_pairs(const Config& config);

// Pairs × tiles. The ROI (reference image) is carried into each pair's left image through the
// RPCs; tiles the right image does not see are left out.
Plan make_plan(const Config& config);

// A pair's folder, relative to the output folder: "pairs/LL_RR" (its units' folders and its
// survey are inside).
std::string pair_dir(int left, int right);

// A hash of `text` that is the same on every run, platform and compiler (FNV-1a, 64 bits, hex).
std::string stable_hash(const std::string& text);

// The unit's fingerprint: what must match for its outputs to be reused (the unit and every
// config key that changes its result).
std::string unit_fingerprint(const Plan& plan, const Unit& unit);
// The sha256 of each of image i's mask files (null for a missing one): an edited mask
// recomputes what read it.
nlohmann::json mask_digests(const Config& config, int image);

nlohmann::json to_json(const Plan& plan);
void write_plan(const std::filesystem::path& path, const Plan& plan,
                const io::Provenance& provenance);
// Error(Input) naming the file for anything that is not a plan of this version.
Plan read_plan(const std::filesystem::path& path);

}  // namespace diastereo::pipeline
