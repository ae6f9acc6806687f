#pragma once
// The small synchronic scene the end-to-end tests share (128 m, two 256×256 views with their xyz
// rasters), rectified by the real rpc-rectify with the scene's altitude range: disparity range
// about [50, 150] px.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "diastereo/synth/dataset.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {

struct SmallSyntheticPair {
  int epsg = 0;                 // of the scene (its UTM zone)
  std::filesystem::path rect;   // <dir>/rect/rect.json
  CommandResult rectification;  // of rpc-rectify: check exit_code
};

// Writes left/right.tif (+ .xyz.tif) and the GT into `dir`, then rectifies into <dir>/rect.
inline SmallSyntheticPair make_small_synthetic_pair(const std::filesystem::path& dir) {
  synth::DatasetSpec spec = synth::preset_spec("synchronic");
  spec.scene.size_m = 128;
  for (synth::ViewSpec& v : spec.views) v.width = v.height = 256, v.supersampling = 2;
  const nlohmann::json doc = synth::write_dataset(spec, {dir, true, false, "plain", "SYN", {}},
                                                  {"test", "0", "test", "x"}, Execution{});
  SmallSyntheticPair pair;
  pair.epsg = doc["epsg"].get<int>();
  pair.rect = dir / "rect" / "rect.json";
  pair.rectification = run_tool(
      "rpc-rectify", shell_quoted(dir / "left.tif") + " " + shell_quoted(dir / "right.tif") +
                         " -o " + shell_quoted(dir / "rect") + " --quiet --alt-range -40 60");
  return pair;
}

}  // namespace diastereo::test
