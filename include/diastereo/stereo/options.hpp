#pragma once
// The matchers' options (docs/config.md, /matcher; docs/sgm-match.md, docs/monster-infer.md),
// declared once each (io/options.hpp): sgm-match's flags, the config's matcher section and the
// disparity sidecar's params all come from these tables. This stage owns their names, defaults
// (SgmOptions, MonsterInferJob) and checks; the pipeline config only hands it its section and
// chooses between the two matchers.

#include "diastereo/io/options.hpp"
#include "diastereo/stereo/monster_infer.hpp"
#include "diastereo/stereo/sgm.hpp"

namespace diastereo::stereo {

// SGM / MGM: census, paths, penalties, sub-pixel, filters, memory limit.
const io::OptionTable<SgmOptions>& sgm_options();

// MonSter's keys in a config: model, device, precision. The model's presence is the caller's to
// require: only a config that chooses this matcher needs one.
const io::OptionTable<MonsterInferJob>& monster_options();

}  // namespace diastereo::stereo
