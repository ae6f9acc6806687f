#include "diastereo/stereo/options_json.hpp"

namespace diastereo::stereo {

void read_sgm_keys(io::JsonSection& s, SgmOptions& o) {
  s.get("paths", o.paths);
  s.get("mgm", o.mgm);
  std::optional<std::array<double, 2>> census;
  s.numbers("census", census);
  if (census) o.census = {int((*census)[0]), int((*census)[1])};
  s.get("p1", o.p1);
  s.get("p2", o.p2);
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
  section["memory_limit_mb"] = o.memory_limit_mb;
}

void read_monster_keys(io::JsonSection& s, MonsterInferJob& job, const std::filesystem::path& base) {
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
