// diastereo run as a user runs it: a small synthetic pair cut into 4 tiles gives the same DSM as
// one tile (no seams), a rerun reuses the complete units and recomputes only a damaged one, a
// failing unit is reported with exit code 5 while the others go on, plan / run-unit / merge give
// the DSM of run, and on the real Pléiades pair the DSM agrees with s2p's.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/dsm_comparison.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

Comparison compare(const ImageF& a, const ImageF& b, double far_m = 1.0) {
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  return compare_dsms(a, b, far_m);
}

class Pipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new ScratchDir;
    // The preset at its own size (512² views): tiles of 256 px are then 4 units, each big
    // enough for its disparity range (~100 px); much smaller tiles would measure SGM's border
    // effects, not the tiling.
    const synth::DatasetSpec spec = synth::preset_spec("synchronic");
    synth::write_dataset(spec, {scratch_->path() / "scene", false, false, "plain", "SYN", {}},
                         {"test", "0", "test", "x"}, Execution{});
  }
  static void TearDownTestSuite() { delete scratch_; }

  // A config over the scene with tiles of `tile` px, writing to `name`; returns its path.
  static fs::path config(const std::string& name, int tile, const json& extra = json::object()) {
    json doc = {{"images", {"scene/left.tif", "scene/right.tif"}},
                {"altitude_range", {-40, 60}},
                {"tiles", {{"size", tile}}},
                {"dsm", {{"like", "scene/gt_dsm.tif"}}},
                {"output", name}};
    doc.update(extra);
    const fs::path path = scratch_->path() / (name + ".json");
    write_text(path, doc.dump(2));
    return path;
  }
  static fs::path out(const std::string& name) { return scratch_->path() / name; }
  static json run_log(const std::string& name) {
    return io::read_sidecar(out(name) / "run.json", "run");
  }

  static inline ScratchDir* scratch_ = nullptr;
};

// The DSM cells within `band` cells of where the left image's tile borders (column and row
// `at`) land on the ground (localized at the scene's ground height, 0 m).
std::vector<std::uint8_t> seam_cells(const fs::path& scene, int at, int band) {
  const io::RasterInfo gt = io::raster_info(scene / "gt_dsm.tif");
  const std::array<double, 6> g = *gt.geotransform;
  const rpc::RpcModel left = rpc::read_rpc(scene / "left.tif");
  const io::CrsTransform to_grid("EPSG:4326", "EPSG:" + std::to_string(*gt.epsg));
  std::vector<std::uint8_t> seam(std::size_t(gt.width) * gt.height, 0);
  auto mark = [&](double x, double y) {
    const rpc::Localization l = rpc::localize(left, {x, y}, 0.0);
    double e = l.lon, n = l.lat;
    if (!l.converged || !to_grid.forward(e, n)) return;
    const int c = int(std::floor((e - g[0]) / g[1])), r = int(std::floor((n - g[3]) / g[5]));
    for (int dr = -band; dr <= band; ++dr)
      for (int dc = -band; dc <= band; ++dc)
        if (c + dc >= 0 && r + dr >= 0 && c + dc < gt.width && r + dr < gt.height)
          seam[std::size_t(r + dr) * gt.width + c + dc] = 1;
  };
  for (double t = 0; t < 512; t += 0.25) mark(at - 0.5, t), mark(t, at - 0.5);
  return seam;
}

// The same inputs give the same DSM bytes whatever the threads and the units run at once:
// 4 units of 256 px at 1 thread and one unit at a time, then 2 threads with 2 units at once
// (each unit then shares the threads), and 3 threads with 1 unit.
TEST_F(Pipeline, DsmIsByteIdenticalWhateverTheThreadsAndParallelUnits) {
  const std::string runs[][3] = {
      {"det_1x1", "1", "1"}, {"det_2x2", "2", "2"}, {"det_3x1", "3", "1"}};
  std::string first;
  for (const auto& [name, threads, units] : runs) {
    const json extra = {{"threads", std::stoi(threads)}, {"parallel_units", std::stoi(units)}};
    const CommandResult r =
        run_tool("diastereo", "run " + shell_quoted(config(name, 256, extra)) + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    EXPECT_EQ(run_log(name)["units"].size(), 4u);
    const std::string bytes = read_text(out(name) / "dsm.tif");
    ASSERT_GT(bytes.size(), 100000u);
    if (first.empty())
      first = bytes;
    else
      EXPECT_TRUE(bytes == first) << name << " differs from det_1x1";
  }
}

TEST_F(Pipeline, TilesLeaveNoSeams) {
  CommandResult run =
      run_tool("diastereo", "run " + shell_quoted(config("one", 1024)) + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = run_tool("diastereo", "run " + shell_quoted(config("four", 256)) + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run_log("one")["units"].size(), 1u);
  EXPECT_EQ(run_log("four")["units"].size(), 4u);
  const ImageF one = io::read_raster(out("one") / "dsm.tif");
  const ImageF four = io::read_raster(out("four") / "dsm.tif");
  const Comparison c = compare(four, one);
  ASSERT_GT(c.both, 150000u);  // of the 512² GT grid: what both views see
  // Each tile is matched on its own window of the pair's canvas, so the two DSMs differ a
  // little, near the tile borders (measured: 0.03 % of the cells lost there, 0.006 % elsewhere,
  // none > 1 m apart): no tolerance can be 0. A seam is a difference *concentrated at the tile
  // borders*: along them (±3 m) the tiled DSM must not lose more cells, nor be farther from the
  // single-tile one, than elsewhere.
  const std::vector<std::uint8_t> seam = seam_cells(scratch_->path() / "scene", 256, 6);
  std::size_t in_seam[2] = {}, lost[2] = {}, far[2] = {};
  for (std::size_t i = 0; i < one.size(); ++i) {
    if (!std::isfinite(one.data()[i])) continue;
    const int k = seam[i];
    ++in_seam[k];
    if (!std::isfinite(four.data()[i]))
      ++lost[k];
    else if (std::abs(four.data()[i] - one.data()[i]) > 1.0)
      ++far[k];
  }
  ASSERT_GT(in_seam[1], 5000u);
  const double lost_seam = double(lost[1]) / in_seam[1], lost_rest = double(lost[0]) / in_seam[0];
  const double far_seam = double(far[1]) / in_seam[1], far_rest = double(far[0]) / in_seam[0];
  std::cout << "tiles: lost " << lost_seam << " at the seams vs " << lost_rest
            << " elsewhere; > 1 m " << far_seam << " vs " << far_rest << "\n";
  EXPECT_LT(lost_seam, 1.5 * lost_rest + 0.01);
  EXPECT_LT(far_seam, 1.5 * far_rest + 0.01);
  EXPECT_LT(lost_rest, 0.1);
  EXPECT_LT(c.median_abs, 0.2);
  // Against the scene's truth, the paper's metric.
  run = run_tool("eval-mae", "--pred " + shell_quoted(out("four") / "dsm.tif") + " --gt " +
                                 shell_quoted(scratch_->path() / "scene" / "gt_dsm.tif") + " -o " +
                                 shell_quoted(out("four") / "report.json") + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json report = io::read_sidecar(out("four") / "report.json", "evaluation");
  EXPECT_LT(report["variants"]["raw"]["mae"].get<double>(), 1.0);
}

TEST_F(Pipeline, RerunReusesCompleteUnitsAndRedoesDamagedOnes) {
  const fs::path cfg = config("rerun", 256);
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet").exit_code, 0);
  const ImageF first = io::read_raster(out("rerun") / "dsm.tif");
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet").exit_code, 0);
  const json reused = run_log("rerun");  // named: a temporary's ["units"] would dangle
  for (const json& u : reused["units"]) EXPECT_EQ(u["status"], "skipped");
  const std::string damaged = run_log("rerun")["units"][2]["dir"];
  fs::remove(out("rerun") / damaged / "cloud.ply");
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet").exit_code, 0);
  const json log = run_log("rerun");
  for (const json& u : log["units"])
    EXPECT_EQ(u["status"], u["dir"] == damaged ? "ok" : "skipped") << u["dir"];
  const Comparison c = compare(io::read_raster(out("rerun") / "dsm.tif"), first, 0);
  EXPECT_EQ(c.far, 0u);
  EXPECT_EQ(c.only_a + c.only_b, 0u);
}

// Disk trouble after a unit finished: its unit.json says ok, but a file it vouches for (sizes
// and SHA-256 in unit.json) is cut short or has a flipped byte. The rerun recomputes that unit,
// every stage, and the DSM is byte-identical to the clean run's.
TEST_F(Pipeline, RerunDetectsTruncatedOrDamagedOutputsOfAnOkUnit) {
  const fs::path cfg = config("damaged", 256);
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet").exit_code, 0);
  const std::string clean = read_text(out("damaged") / "dsm.tif");
  const json first_log = run_log("damaged");
  const fs::path cut = out("damaged") / first_log["units"][1]["dir"].get<std::string>();
  const fs::path flipped = out("damaged") / first_log["units"][3]["dir"].get<std::string>();
  const json record = io::read_sidecar(cut / "unit.json", "unit");
  ASSERT_EQ(record["outputs"]["cloud.ply"]["bytes"].get<std::uintmax_t>(),
            fs::file_size(cut / "cloud.ply"));
  fs::resize_file(cut / "cloud.ply", fs::file_size(cut / "cloud.ply") / 2);
  std::string disparity = read_text(flipped / "disp.tif");
  disparity[disparity.size() / 2] ^= 0x20;
  write_text(flipped / "disp.tif", disparity);
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet").exit_code, 0);
  const json log = run_log("damaged");  // a named copy: a temporary would die before the loop
  for (const json& u : log["units"]) {
    const bool redone = u["index"] == 1 || u["index"] == 3;
    EXPECT_EQ(u["status"], redone ? "ok" : "skipped") << u["dir"];
    EXPECT_EQ(u["timings_s"].contains("match"), redone) << u["dir"];
  }
  EXPECT_TRUE(read_text(out("damaged") / "dsm.tif") == clean);
}

TEST_F(Pipeline, ConfigChangeRecomputesEveryStage) {
  ASSERT_EQ(
      run_tool("diastereo", "run " + shell_quoted(config("change", 256)) + " --quiet").exit_code,
      0);
  const json p2 = {{"matcher", {{"p2", 64}}}};
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(config("change", 256, p2)) + " --quiet")
                .exit_code,
            0);
  const json log = run_log("change");
  for (const json& u : log["units"]) {
    EXPECT_EQ(u["status"], "ok");
    for (const char* stage : {"rectify", "match", "triangulate"})
      EXPECT_TRUE(u["timings_s"].contains(stage)) << u["dir"] << " " << stage;
  }
}

TEST_F(Pipeline, FailingUnitIsReportedAndTheOthersGoOn) {
  const fs::path cfg = config("failing", 256);
  ASSERT_EQ(run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet").exit_code, 0);
  const std::string broken = run_log("failing")["units"][1]["dir"];
  write_text(out("failing") / broken / "rect" / "rect.json", "{ not json");
  const CommandResult run =
      run_tool("diastereo", "run " + shell_quoted(cfg) + " --quiet --from match");
  EXPECT_EQ(run.exit_code, 5) << run.err;
  EXPECT_NE(run.err.find(broken), std::string::npos) << run.err;
  const json log = run_log("failing");
  EXPECT_EQ(log["failed"], json({1}));
  for (const json& u : log["units"])
    EXPECT_EQ(u["status"], u["index"] == 1 ? "failed" : "ok") << u["dir"];
  EXPECT_TRUE(fs::exists(out("failing") / "dsm.tif"));  // from the three good units
  const json unit = io::read_sidecar(out("failing") / broken / "unit.json", "unit");
  EXPECT_EQ(unit["status"], "failed");
  EXPECT_NE(unit["error"].get<std::string>().find("rect.json"), std::string::npos);
}

TEST_F(Pipeline, PlanRunUnitMergeGiveTheDsmOfRun) {
  const fs::path cfg = config("batch", 256);
  CommandResult r = run_tool("diastereo", "plan " + shell_quoted(cfg) + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "4\n");
  const fs::path plan = out("batch") / "plan.json";
  r = run_tool("diastereo", "merge " + shell_quoted(plan) + " --quiet");
  EXPECT_EQ(r.exit_code, 5) << r.err;  // nothing done yet: says which units are missing
  EXPECT_NE(r.err.find("4 of 4 units are not complete"), std::string::npos) << r.err;
  // The pairs' survey first, as submit.sh does; the units then reuse it.
  r = run_tool("diastereo", "survey " + shell_quoted(plan) + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path survey = out("batch") / "pairs" / "00_01" / "survey.json";
  ASSERT_TRUE(fs::exists(survey));
  const auto surveyed = fs::last_write_time(survey);
  for (int i = 3; i >= 0; --i)  // any order
    ASSERT_EQ(run_tool("diastereo", "run-unit " + shell_quoted(plan) + " --index " +
                                        std::to_string(i) + " --quiet")
                  .exit_code,
              0);
  EXPECT_EQ(fs::last_write_time(survey), surveyed);  // reused, not surveyed again
  r = run_tool("diastereo", "run-unit " + shell_quoted(plan) + " --index 4 --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ASSERT_EQ(run_tool("diastereo", "merge " + shell_quoted(plan) + " --quiet").exit_code, 0);
  ASSERT_EQ(
      run_tool("diastereo", "run " + shell_quoted(config("batch_ref", 256)) + " --quiet").exit_code,
      0);
  const Comparison c = compare(io::read_raster(out("batch") / "dsm.tif"),
                               io::read_raster(out("batch_ref") / "dsm.tif"), 0);
  EXPECT_EQ(c.far, 0u);
  EXPECT_EQ(c.only_a + c.only_b, 0u);
}

TEST_F(Pipeline, BadConfigIsRefused) {
  const fs::path path = scratch_->path() / "bad.json";
  write_text(path, R"({"images": ["scene/left.tif", "scene/right.tif"], "tile": {"size": 9}})");
  const CommandResult r = run_tool("diastereo", "run " + shell_quoted(path));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("unknown key /tile"), std::string::npos) << r.err;
}

// The diachronic preset (winter with snow / summer) through the classical path: SIFT finds too
// few matches to register the pair, the rectification falls back to the altitude range (said in
// rect.json), census SGM matches little across the seasons, and the DSM is poor: measured raw MAE
// 11.2 m here (one tile; 7.0 m with the demo's 256-px tiles; 12.1 ± 1.4 m over 3 seeds through
// the single stages) against 0.5 m for the synchronic preset; the run is deterministic. The bound
// (15 m) catches a chain that breaks further (wrong sign, wrong grid: tens of metres, or no DSM);
// the gap to the synchronic figure is the problem the paper's network solves. Those figures
// are with milestone 1's filters (speckle 25/1, no uniqueness test, LR τ 1), set here; with
// today's defaults (docs/design/dense-accuracy.md) the filters reject nearly every match
// across the seasons, and the run says so instead of writing such a DSM (the next test).
class PipelineDiachronic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new ScratchDir;
    const synth::DatasetSpec spec = synth::preset_spec("diachronic");
    synth::write_dataset(spec, {scratch_->path() / "scene", false, false, "plain", "SYN", {}},
                         {"test", "0", "test", "x"}, Execution{});
  }
  static void TearDownTestSuite() { delete scratch_; }

  // Runs diastereo on the winter/summer pair (one tile) into `name`, with `extra` keys.
  static CommandResult run(const std::string& name, const json& extra) {
    json doc = {{"images", {"scene/winter.tif", "scene/summer.tif"}},
                {"altitude_range", {-40, 60}},
                {"tiles", {{"size", 1024}}},
                {"dsm", {{"like", "scene/gt_dsm.tif"}}},
                {"output", name}};
    doc.merge_patch(extra);
    write_text(*scratch_ / (name + ".json"), doc.dump());
    return run_tool("diastereo", "run " + shell_quoted(*scratch_ / (name + ".json")) + " --quiet");
  }
  static fs::path out(const std::string& name) { return scratch_->path() / name; }

  static inline ScratchDir* scratch_ = nullptr;
};

TEST_F(PipelineDiachronic, ClassicalPathRunsAndIsPoor) {
  const json milestone1_filters = {{"matcher",
                                    {{"speckle_size", 25},
                                     {"speckle_range", 1},
                                     {"uniqueness", 1},
                                     {"left_right_tau", 1},
                                     {"subpixel_from", "costs"}}},
                                   {"dsm", {{"aggregation", "max"}}}};
  CommandResult r = run("poor", milestone1_filters);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json log = io::read_sidecar(out("poor") / "run.json", "run");
  const fs::path unit = out("poor") / log["units"][0]["dir"].get<std::string>();
  const json rect = io::read_sidecar(unit / "rect" / "rect.json", "rectification");
  EXPECT_FALSE(rect["fallback"].is_null());
  r = run_tool("eval-mae", "--pred " + shell_quoted(out("poor") / "dsm.tif") + " --gt " +
                               shell_quoted(scratch_->path() / "scene" / "gt_dsm.tif") + " -o " +
                               shell_quoted(out("poor") / "report.json") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json report = io::read_sidecar(out("poor") / "report.json", "evaluation");
  const double mae = report["variants"]["raw"]["mae"].get<double>();
  std::cout << "diachronic classical MAE " << mae << " m\n";
  EXPECT_LT(mae, 15.0);
}

// The same pair with the default filters: the tile keeps under 5 % of its pixels, fails its
// checks with the pair's whole range too, and the run exits 5 naming the unit, with no DSM
// that looks finished.
TEST_F(PipelineDiachronic, DefaultFiltersRefuseTheSeasonChangeHonestly) {
  const CommandResult r = run("refused", json::object());
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_NE(r.err.find("got a height"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out("refused") / "dsm.tif"));
}

// The real Pléiades pair over s2p's test ROI (700 px), on s2p's DSM grid, with `matcher` over
// the pipeline's defaults; prints and returns the comparison with s2p's DSM.
Comparison run_pleiades_against_s2p(const fs::path& left, const fs::path& right,
                                    const fs::path& s2p, const json& matcher,
                                    const std::string& label) {
  ScratchDir scratch;
  const json doc = {{"images", {left.string(), right.string()}},
                    {"roi", {{"x", 150}, {"y", 150}, {"w", 700}, {"h", 700}}},
                    {"matcher", matcher},
                    {"dsm", {{"like", s2p.string()}}},
                    {"output", "out"}};
  write_text(scratch / "config.json", doc.dump());
  const CommandResult r =
      run_tool("diastereo", "run " + shell_quoted(scratch / "config.json") + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (r.exit_code != 0) return {};
  const Comparison c =
      compare(io::read_raster(scratch.path() / "out" / "dsm.tif"), io::read_raster(s2p), 1.0);
  std::cout << "Pleiades vs s2p, " << label << ": mean " << c.mean << " m, MAE " << c.mae
            << " m, p99 |d| " << c.p99_abs << " m, valid " << 100 * c.valid_ratio()
            << " % of s2p's\n";
  return c;
}

// At the defaults (512-px tiles, SGM, the DSM mean as s2p, single-cell holes filled).
// Measured: mean −0.033 m, MAE 0.281 m, p99 1.22 m, our valid cells 101.3 % of s2p's (95.2 %
// without the filling; milestone 1: −0.034, 0.41, 1.89, 96.8 %). Issue 15's MAE bound
// (≤ 0.25 m) is met by s2p's selection rule below, not here: the defaults are the more accurate on
// ground truth (docs/design/dense-accuracy.md, "The overcount fix"); these bounds hold what they
// reach.
TEST(PipelinePleiades, AgreesWithS2p) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  const Comparison c = run_pleiades_against_s2p(left, right, s2p, json::object(), "defaults");
  EXPECT_LT(std::abs(c.mean), 0.05);
  EXPECT_LT(c.mae, 0.31);
  EXPECT_LT(c.p99_abs, 1.4);
  EXPECT_GE(c.valid_ratio(), 0.99);
}

// s2p's selection rule (MGM, the data term counted once: configs/pleiades_s2p_selection.json)
// meets issue 15's bounds. Measured: mean −0.036 m, MAE 0.241 m, p99 1.02 m, 104.9 % of s2p's
// cells (99.4 % before the single-cell hole filling); SGM with the overcount fix alone gave
// 0.249 m and 98.8 %.
TEST(PipelinePleiades, S2pSelectionRuleMeetsTheAgreementBounds) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  const json config = json::parse(
      read_text(fs::path(DIASTEREO_SOURCE_DIR) / "configs" / "pleiades_s2p_selection.json"));
  const Comparison c =
      run_pleiades_against_s2p(left, right, s2p, config.at("matcher"), "s2p's selection rule");
  EXPECT_LE(std::abs(c.mean), 0.05);
  EXPECT_LE(c.mae, 0.25);
  EXPECT_LE(c.p99_abs, 1.5);
  EXPECT_GE(c.valid_ratio(), 0.99);
}

}  // namespace
}  // namespace diastereo::test
