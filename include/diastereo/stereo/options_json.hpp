#pragma once
// The matcher options a configuration may set (docs/config.md, /matcher). This stage owns their
// names, defaults (SgmOptions, MonsterInferJob) and checks; the pipeline config only hands it
// its section and chooses between the two matchers.

#include <nlohmann/json.hpp>

#include "diastereo/io/json_section.hpp"
#include "diastereo/stereo/monster_infer.hpp"
#include "diastereo/stereo/sgm.hpp"

namespace diastereo::stereo {

// Reads the keys present into `options` and checks the result (check_options), reporting a
// failure at the section. Other keys of the section are left to their owners.
void read_sgm_keys(io::JsonSection& section, SgmOptions& options);

// The same keys with their values, added to `section`.
void write_sgm_keys(const SgmOptions& options, nlohmann::json& section);

// MonSter's keys: model (relative to `base`), device and precision. The model's presence is
// the caller's to require: only a config that chooses this matcher needs one.
void read_monster_keys(io::JsonSection& section, MonsterInferJob& job,
                       const std::filesystem::path& base);
void write_monster_keys(const MonsterInferJob& job, nlohmann::json& section);

}  // namespace diastereo::stereo
