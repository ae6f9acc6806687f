#pragma once
// The small synthetic pair the rectification tests share: a 128-m scene seen by two 256² views
// (no supersampling), their RPCs and sizes as rectify::PairInputs, and the exact
// correspondences from the xyz rasters.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/synthetic_truth.hpp"

namespace diastereo::test {

struct RectifyPair {
  rectify::PairInputs inputs;
  Truth truth;
};

// Writes the views of `spec` into `dir`; `swap` makes the second view the left one.
inline RectifyPair make_rectify_pair(const std::filesystem::path& dir, synth::DatasetSpec spec,
                                     bool swap = false) {
  spec.scene.size_m = 128;
  for (synth::ViewSpec& v : spec.views) v.width = v.height = 256, v.supersampling = 1;
  const nlohmann::json doc = synth::write_dataset(spec, {dir, true, false, "plain", "SYN", {}},
                                                  {"test", "0", "test", "x"}, Execution{});
  std::string l = spec.views[0].name, r = spec.views[1].name;
  if (swap) std::swap(l, r);
  RectifyPair p;
  p.inputs.left_rpc = rpc::read_rpc(dir / (l + ".tif"));
  p.inputs.right_rpc = rpc::read_rpc(dir / (r + ".tif"));
  p.inputs.left_size = p.inputs.right_size = {256, 256};
  p.truth = exact_correspondences(dir, l, r, doc["epsg"].get<int>());
  return p;
}

}  // namespace diastereo::test
