#include "diastereo/stereo/options_json.hpp"

namespace diastereo::stereo {

void read_sgm_keys(io::JsonSection& s, SgmOptions& o) {
  s.get("paths", o.paths);
  s.get("mgm", o.mgm);
  std::optional<std::array<int, 2>> census;
  s.integers("census", census);
  if (census) o.census = {(*census)[0], (*census)[1]};
  s.get("p1", o.p1);
  s.get("p2", o.p2);
  s.get("mgm_neighbours", o.mgm_neighbours);
  std::string subpixel = to_string(o.subpixel);
  s.get("subpixel", subpixel);
  s.require_known_name("subpixel", subpixel, parse_subpixel);
  o.subpixel = parse_subpixel(subpixel);
  std::string subpixel_from = subpixel_source_name(o.subpixel_from_costs);
  s.get("subpixel_from", subpixel_from);
  s.require_known_name("subpixel_from", subpixel_from, parse_subpixel_from_costs);
  o.subpixel_from_costs = parse_subpixel_from_costs(subpixel_from);
  s.get("uniqueness", o.uniqueness);
  s.get("left_right", o.left_right);
  s.get("left_right_tau", o.left_right_tau);
  s.get("median", o.median);
  s.get("speckle_size", o.speckle_size);
  s.get("speckle_range", o.speckle_range);
  s.get("rim_jump", o.rim_jump);
  s.get("rim_reach", o.rim_reach);
  if (s.has("overcount_fix")) {
    bool fix = false;
    s.get("overcount_fix", fix);
    o.overcount_fix = fix;
  }
  s.get("memory_limit_mb", o.memory_limit_mb);
  s.require(o.memory_limit_mb > 0, "memory_limit_mb", "positive");
  // Checked when the config is loaded, not when a unit reaches its match step.
  try {
    check_options(o);
  } catch (const Error& e) {
    s.fail("", std::string("SGM options that sgm-match accepts (") + e.what() + ")");
  }
}

void write_sgm_keys(const SgmOptions& o, nlohmann::json& section) {
  section["paths"] = o.paths;
  section["mgm"] = o.mgm;
  section["census"] = {o.census.width, o.census.height};
  section["p1"] = o.p1;
  section["p2"] = o.p2;
  section["mgm_neighbours"] = o.mgm_neighbours;
  section["subpixel"] = to_string(o.subpixel);
  section["subpixel_from"] = subpixel_source_name(o.subpixel_from_costs);
  section["uniqueness"] = o.uniqueness;
  section["left_right"] = o.left_right;
  section["left_right_tau"] = o.left_right_tau;
  section["median"] = o.median;
  section["speckle_size"] = o.speckle_size;
  section["speckle_range"] = o.speckle_range;
  section["rim_jump"] = o.rim_jump;
  section["rim_reach"] = o.rim_reach;
  // null: the stage's rule (on with MGM only)
  section["overcount_fix"] = o.overcount_fix ? nlohmann::json(*o.overcount_fix) : nlohmann::json();
  section["memory_limit_mb"] = o.memory_limit_mb;
}

void read_monster_keys(io::JsonSection& s, MonsterInferJob& job,
                       const std::filesystem::path& base) {
  s.path("model", job.model, base);
  s.get("device", job.device);
  s.get("precision", job.precision);
}

void write_monster_keys(const MonsterInferJob& job, nlohmann::json& section) {
  section["model"] = io::optional_path_json(job.model);
  section["device"] = job.device;
  section["precision"] = job.precision;
}

}  // namespace diastereo::stereo
