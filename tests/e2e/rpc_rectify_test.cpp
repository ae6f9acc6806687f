// rpc-rectify run as a user runs it, on the real Pléiades pair and on synthetic pairs.

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/synthetic_truth.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
double median_abs(std::vector<double> v) {
  for (double& x : v) x = std::abs(x);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double quantile_abs(std::vector<double> v, double p) {
  for (double& x : v) x = std::abs(x);
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * (v.size() - 1))];
}

// SIFT matches found afresh on the rectified pair: an independent check of its rows.
nlohmann::json match_rectified(const fs::path& dir) {
  const CommandResult r = run_tool(
      "lightglue-match", shell_quoted(dir / "left.tif") + " " + shell_quoted(dir / "right.tif") +
                             " -o " + shell_quoted(dir / "check.json") + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(read_text(dir / "check.json"))["matches"];
}

TEST(RpcRectifyCli, PleiadesPairRowsAlignAndTheRangeHoldsTheMatches) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  ScratchDir dir;
  const CommandResult r =
      run_tool("rpc-rectify", shell_quoted(left) + " " + shell_quoted(right) + " -o " +
                                  shell_quoted(dir.path()) + " --roi 150 150 700 700 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const rectify::RectifiedPair pair = rectify::read_rectification(dir / "rect.json");
  EXPECT_TRUE(pair.rectification.fallback.empty());
  const nlohmann::json matches = match_rectified(dir.path());
  ASSERT_GT(matches.size(), 200u);
  std::vector<double> vertical;
  int inside = 0;
  for (const auto& m : matches) {
    vertical.push_back(m[1].get<double>() - m[3].get<double>());
    const double d = m[0].get<double>() - m[2].get<double>();
    inside += d >= pair.rectification.d_min && d <= pair.rectification.d_max;
  }
  std::printf(
      "[ pleiades   ] %zu check matches: |vL-vR| median %.3f px, p99 %.3f px, %.1f%% in [%.1f, "
      "%.1f]\n",
      matches.size(), median_abs(vertical), quantile_abs(vertical, 0.99),
      100.0 * inside / matches.size(), pair.rectification.d_min, pair.rectification.d_max);
  EXPECT_LT(median_abs(vertical), 0.2);
  EXPECT_GE(inside, 0.99 * matches.size());
}

struct SyntheticRun {
  Truth truth;
  rectify::RectifiedPair pair;
  CommandResult result;
};

SyntheticRun rectify_synthetic(const fs::path& dir, synth::DatasetSpec spec,
                               const std::string& extra = "") {
  spec.scene.size_m = 128;
  for (synth::ViewSpec& v : spec.views) v.width = v.height = 256, v.supersampling = 2;
  const nlohmann::json doc = synth::write_dataset(spec, {dir, true, false, "plain", "SYN", {}},
                                                  {"test", "0", "test", "x"}, Execution{});
  const std::string l = spec.views[0].name, r = spec.views[1].name;
  SyntheticRun run;
  run.truth = exact_correspondences(dir, l, r, doc["epsg"].get<int>());
  run.result = run_tool("rpc-rectify", shell_quoted(dir / (l + ".tif")) + " " +
                                           shell_quoted(dir / (r + ".tif")) + " -o " +
                                           shell_quoted(dir / "rect") + " --quiet " + extra);
  if (run.result.exit_code == 0) run.pair = rectify::read_rectification(dir / "rect" / "rect.json");
  return run;
}

void expect_exact_rows(const SyntheticRun& run, double median_px, double p99_px) {
  const rectify::Rectification& r = run.pair.rectification;
  std::vector<double> vertical;
  double dmin = 1e9, dmax = -1e9;
  for (const match::Match& m : run.truth.pairs) {
    const Point2 a = r.h_left.apply(m.left), b = r.h_right.apply(m.right);
    vertical.push_back(a.y - b.y);
    dmin = std::min(dmin, a.x - b.x), dmax = std::max(dmax, a.x - b.x);
  }
  std::printf(
      "[ synthetic  ] %zu exact matches: |vL-vR| median %.3f px, p99 %.3f px; true d [%.1f, %.1f] "
      "in [%.1f, %.1f]; "
      "%d SIFT matches used; s = %.3f\n",
      run.truth.pairs.size(), median_abs(vertical), quantile_abs(vertical, 0.99), dmin, dmax,
      r.d_min, r.d_max, r.matches_used, r.vertical_s);
  EXPECT_LT(median_abs(vertical), median_px);
  EXPECT_LT(quantile_abs(vertical, 0.99), p99_px);
  EXPECT_GT(dmin, 0.0);
  EXPECT_GE(dmin, r.d_min);
  EXPECT_LE(dmax, r.d_max);
}

TEST(RpcRectifyCli, SynchronicSyntheticPairWithSift) {
  ScratchDir dir;
  // The scene spans about −28 to +40 m: the altitude range a DEM would give. Without it the
  // range would come from the SIFT matches alone, which miss the towers' roofs.
  const SyntheticRun run =
      rectify_synthetic(dir.path(), synth::preset_spec("synchronic"), "--alt-range -40 60");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.err;
  EXPECT_TRUE(run.pair.rectification.fallback.empty());
  expect_exact_rows(run, 0.05, 0.2);
}

TEST(RpcRectifyCli, PointingBiasIsRemovedBySiftVerticalCorrection) {
  ScratchDir dir;
  synth::DatasetSpec spec = synth::preset_spec("synchronic");
  spec.views[1].rpc_bias_x_px = 2.0;
  spec.views[1].rpc_bias_y_px = -3.0;
  const SyntheticRun run = rectify_synthetic(dir.path(), spec, "--alt-range -40 60");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.err;
  EXPECT_GT(std::abs(run.pair.rectification.before.median), 1.0);  // the sidecar shows it before…
  EXPECT_LT(std::abs(run.pair.rectification.after.median), 0.01);  // …and after
  expect_exact_rows(run, 0.1, 0.3);
}

TEST(RpcRectifyCli, DiachronicPairWithoutMatchesFallsBackLoudly) {
  ScratchDir dir;
  // --min-matches above any possible count forces the fallback; its range must hold every
  // true disparity of the scene's altitude range.
  const SyntheticRun run = rectify_synthetic(dir.path(), synth::preset_spec("diachronic"),
                                             "--alt-range -40 60 --min-matches 1000000");
  ASSERT_EQ(run.result.exit_code, 0) << run.result.err;
  EXPECT_FALSE(run.pair.rectification.fallback.empty());
  EXPECT_NE(run.result.err.find("warning:"), std::string::npos)
      << "the fallback must be said on stderr";
  expect_exact_rows(run, 0.3, 1.0);
}

TEST(RpcRectifyCli, BadInputsExitThree) {
  ScratchDir dir;
  const SyntheticRun run = rectify_synthetic(dir.path(), synth::preset_spec("synchronic"));
  const std::string left = shell_quoted(dir / "left.tif"), right = shell_quoted(dir / "right.tif");
  const auto expect_three = [&](const std::string& args, const std::string& says) {
    const CommandResult r = run_tool("rpc-rectify", args + " -o " + shell_quoted(dir / "bad"));
    EXPECT_EQ(r.exit_code, 3) << args << ": " << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
  };
  expect_three(left + " " + left, "same direction");
  expect_three(left + " " + right + " --roi 5000 5000 100 100", "outside the left image");
  io::write_raster(dir / "plain.tif", ImageF(64, 64, 1, 1.0f));
  expect_three(left + " " + shell_quoted(dir / "plain.tif"), "plain.tif");
  EXPECT_FALSE(fs::exists(dir / "bad" / "rect.json"));
}

}  // namespace
}  // namespace diastereo::test
