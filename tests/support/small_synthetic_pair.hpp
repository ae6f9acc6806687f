#pragma once
// The small synchronic scene the end-to-end tests share (128 m, two 256×256 views with their xyz
// rasters), rectified by the real rpc-rectify with the scene's altitude range: disparity range
// about [50, 150] px.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "diastereo/synth/synth_scene.hpp"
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

// A suite over the small pair, made once for all of its tests; each suite has its own (the
// template argument is the suite). A suite that prepares more calls this set-up first:
//   static void SetUpTestSuite() { OnSmallPair::SetUpTestSuite(); if (HasFatalFailure()) return;
//   ... }
template <class Suite>
class OnSmallPair : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new ScratchDir;
    const SmallSyntheticPair scene = make_small_synthetic_pair(scratch_->path());
    ASSERT_EQ(scene.rectification.exit_code, 0) << scene.rectification.err;
    rect_ = new std::filesystem::path(scene.rect);
    epsg_ = scene.epsg;
  }
  static void TearDownTestSuite() {
    delete rect_;
    delete scratch_;
    rect_ = nullptr, scratch_ = nullptr;
  }
  // <scratch>/<name>.tif: where a test writes its outputs.
  static std::filesystem::path output(const std::string& name) {
    return scratch_->path() / (name + ".tif");
  }

  inline static ScratchDir* scratch_ = nullptr;
  inline static std::filesystem::path* rect_ = nullptr;  // <scratch>/rect/rect.json
  inline static int epsg_ = 0;                           // the scene's UTM zone
};

}  // namespace diastereo::test
