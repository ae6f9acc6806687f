// The accuracy the classical path's defaults reach against the ground truth, as a user runs
// it: synth-scene, diastereo run with no option but the GT grid, eval-mae. The bounds are the
// values bench/accuracy_sweep.sh measured for these scenes (docs/design/dense-accuracy.md) plus
// ~10 %: a sub-pixel, sign or grid error, or a filter that stops working, moves them far more.
// For reference, s2p on the same views: hard seed 1 MAE 0.550 m, median 0.128 m; synchronic
// seed 1 MAE 0.409 m, median 0.184 m. The buildings' share guards the blind range: a survey
// that misses the tall roofs gives a better MAE (their edges' errors are gone with them) and a
// DSM without its buildings.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "support/dsm_comparison.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Floor {
  const char* name;
  const char* preset;
  int seed;
  // Measured 0.287 / 0.126 (hard 1), 0.325 / 0.180 (synchronic 1), 0.335 / 0.132 (hard 3);
  // before the foreground-rim filter and the single-cell hole filling, 0.320 / 0.129,
  // 0.369 / 0.189 and 0.422 / 0.160.
  double mae_m, median_m;
  // The share of the cells 15 m or more above the scene's median height (the buildings) whose
  // height is within 2 m: measured 0.324 (hard 1: its tallest roofs are still missed), 0.633
  // (synchronic 1) and 0.825 (hard 3); the rim filter takes the roofs' outer ring (0.347,
  // 0.679 and 0.846 without it). Before the survey's height support and looser F-RANSAC,
  // hard seed 3's tall roofs were never searched in a blind run: 0.072.
  double tall_within_2m;
};

// The lower median (as eval::compare_dsms takes its quantiles).
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(0.5 * double(v.size() - 1))];
}

// Of the GT cells 15 m or more above its median, the share the DSM gets within 2 m (after
// removing the median offset; no data counts as wrong).
double tall_cells_within_2m(const fs::path& dsm_path, const fs::path& gt_path) {
  const ImageF dsm = io::read_raster(dsm_path), gt = io::read_raster(gt_path);
  if (dsm.width() != gt.width() || dsm.height() != gt.height()) return -1;  // not on its grid
  std::vector<double> heights, offsets;
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (std::isfinite(gt.data()[i])) heights.push_back(gt.data()[i]);
  const double ground = median(heights);
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (std::isfinite(dsm.data()[i]) && std::isfinite(gt.data()[i]))
      offsets.push_back(dsm.data()[i] - gt.data()[i]);
  const double offset = median(offsets);
  std::size_t tall = 0, right = 0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (!(gt.data()[i] >= ground + 15)) continue;
    ++tall;
    right += std::abs(dsm.data()[i] - gt.data()[i] - offset) < 2;
  }
  return tall ? double(right) / double(tall) : 0;
}

class AccuracyFloor : public ::testing::TestWithParam<Floor> {};

TEST_P(AccuracyFloor, DefaultsStayAtTheMeasuredAccuracy) {
  const Floor f = GetParam();
  ScratchDir scratch;
  const fs::path scene = scratch.path() / "scene";
  CommandResult r =
      run_tool("synth-scene", std::string("--preset ") + f.preset + " --seed " +
                                  std::to_string(f.seed) + " --quiet -o " + shell_quoted(scene));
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
  const double tall =
      tall_cells_within_2m(scratch.path() / "out" / "dsm.tif", scene / "gt_dsm.tif");
  std::cout << f.preset << " seed " << f.seed << ": MAE " << mae << " m, median |e| " << median
            << " m, completeness " << raw["completeness"].get<double>() << ", buildings within 2 m "
            << tall << "\n";
  EXPECT_LT(mae, f.mae_m);
  EXPECT_LT(median, f.median_m);
  EXPECT_GT(raw["completeness"].get<double>(), 0.55);  // measured 0.588, 0.754, 0.597
  EXPECT_GT(tall, f.tall_within_2m);
}

INSTANTIATE_TEST_SUITE_P(Presets, AccuracyFloor,
                         ::testing::Values(Floor{"hard", "hard", 1, 0.32, 0.139, 0.29},
                                           Floor{"synchronic", "synchronic", 1, 0.36, 0.198, 0.58},
                                           Floor{"hard_seed3", "hard", 3, 0.37, 0.146, 0.75}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace diastereo::test
