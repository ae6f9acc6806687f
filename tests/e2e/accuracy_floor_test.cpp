// The accuracy the classical path's defaults reach against the ground truth, as a user runs
// it: synth-scene, diastereo run with no option but the GT grid, eval-mae. The bounds are the
// values bench/accuracy_sweep.sh measured for these scenes (docs/design/dense-accuracy.md) plus
// ~10 %: a sub-pixel, sign or grid error, or a filter that stops working, moves them far more.
// For reference, s2p on the same views: hard seed 1 MAE 0.550 m, median 0.128 m; synchronic
// seed 1 MAE 0.409 m, median 0.184 m.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "diastereo/io/sidecar.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Floor {
  const char* preset;
  double mae_m, median_m;  // measured 0.335 / 0.133 (hard), 0.363 / 0.188 (synchronic)
};

class AccuracyFloor : public ::testing::TestWithParam<Floor> {};

TEST_P(AccuracyFloor, DefaultsStayAtTheMeasuredAccuracy) {
  const Floor f = GetParam();
  ScratchDir scratch;
  const fs::path scene = scratch.path() / "scene";
  CommandResult r = run_tool("synth-scene", std::string("--preset ") + f.preset +
                                                " --seed 1 --quiet -o " + shell_quoted(scene));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json doc = {{"images", {(scene / "left.tif").string(), (scene / "right.tif").string()}},
                    {"dsm", {{"like", (scene / "gt_dsm.tif").string()}}},
                    {"output", (scratch.path() / "out").string()}};
  write_text(scratch / "config.json", doc.dump());
  r = run_tool("diastereo", "run " + shell_quoted(scratch / "config.json") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_tool("eval-mae", "--pred " + shell_quoted(scratch.path() / "out" / "dsm.tif") + " --gt " +
                               shell_quoted(scene / "gt_dsm.tif") + " -o " +
                               shell_quoted(scratch / "report.json") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json raw = io::read_sidecar(scratch / "report.json", "evaluation")["variants"]["raw"];
  const double mae = raw["mae"].get<double>(), median = raw["median_abs"].get<double>();
  std::cout << f.preset << " seed 1: MAE " << mae << " m, median |e| " << median
            << " m, completeness " << raw["completeness"].get<double>() << "\n";
  EXPECT_LT(mae, f.mae_m);
  EXPECT_LT(median, f.median_m);
  EXPECT_GT(raw["completeness"].get<double>(), 0.5);
}

INSTANTIATE_TEST_SUITE_P(Presets, AccuracyFloor,
                         ::testing::Values(Floor{"hard", 0.37, 0.147},
                                           Floor{"synchronic", 0.40, 0.207}),
                         [](const auto& info) { return std::string(info.param.preset); });

}  // namespace
}  // namespace diastereo::test
