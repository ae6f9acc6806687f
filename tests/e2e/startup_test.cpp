// LibTorch is mapped only by a process that runs a network (net/runners.hpp, docs/architecture.md
// §5, "LibTorch on demand"). The dynamic loader's own record (LD_DEBUG=files lists every object
// it maps, dlopen included) is the witness, not a timing: the tools that never run a network
// must not map libtorch_cpu, whatever they do; monster_infer_test.cpp checks the other side
// (monster-infer does map it), which shows this witness can see LibTorch when it is there.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/small_synthetic_pair.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;

// Runs `tool args` with the loader reporting the objects it maps; whether libtorch was one.
bool maps_libtorch(const std::string& tool, const std::string& args, int* exit_code = nullptr) {
  const CommandResult r =
      run_command("LD_DEBUG=files " + std::string(DIASTEREO_BIN_DIR) + "/" + tool + " " + args);
  if (exit_code) *exit_code = r.exit_code;
  EXPECT_NE(r.err.find("file="), std::string::npos) << "LD_DEBUG reported nothing: " << r.err;
  return r.err.find("libtorch") != std::string::npos;
}

class Startup : public OnSmallPair<Startup> {};

TEST_F(Startup, ToolsWithoutANetworkNeverMapLibTorch) {
  for (const char* tool : {"rpc-rectify", "sgm-match", "triangulate", "monster-infer",
                           "lightglue-match", "diastereo", "rasterize-dsm"})
    EXPECT_FALSE(maps_libtorch(tool, "--help")) << tool << " --help";
  int code = -1;
  EXPECT_FALSE(maps_libtorch(
      "sgm-match", shell_quoted(*rect_) + " -o " + shell_quoted(output("disp")) + " --quiet",
      &code));
  EXPECT_EQ(code, 0);
  const fs::path dir = scratch_->path();
  const nlohmann::json config = {
      {"images", {(dir / "left.tif").string(), (dir / "right.tif").string()}},
      {"altitude_range", {-40, 60}},
      {"output", (dir / "run").string()}};
  write_text(dir / "run.json", config.dump());
  EXPECT_FALSE(
      maps_libtorch("diastereo", "run " + shell_quoted(dir / "run.json") + " --quiet", &code));
  EXPECT_EQ(code, 0);
  EXPECT_TRUE(fs::exists(dir / "run" / "dsm.tif"));
}

}  // namespace
}  // namespace diastereo::test
