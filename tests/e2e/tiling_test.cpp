// Every tile size and every ROI (issue: "every tile, every ROI"), as a user runs them: the whole
// real Pléiades pair at tile sizes 256 to 768 and as one tile, each against s2p's DSM and
// against each other; 20 seeded random ROIs, each either right or failed loudly (exit 5); the
// synthetic presets tiled against their ground truth; and the tile checks, which must catch a
// range that misses the scene, retry it, and report what they could not fix.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/dsm_comparison.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct PipelineRun {
  CommandResult result;
  json log;  // run.json (null when the run wrote none)
  fs::path dsm;
};

PipelineRun run_config(const fs::path& dir, const std::string& name, const json& doc) {
  const fs::path config = dir / (name + ".json");
  json full = doc;
  full["output"] = (dir / name).string();
  write_text(config, full.dump(2));
  PipelineRun r;
  r.result = run_tool("diastereo", "run " + shell_quoted(config) + " --quiet");
  const fs::path log = dir / name / "run.json";
  if (fs::exists(log)) r.log = io::read_sidecar(log, "run");
  r.dsm = dir / name / "dsm.tif";
  return r;
}

// Units whose tile took a range the survey could not give (the RPC's or a given one) or that
// fell back inside the rectification.
int fallbacks(const fs::path& out, const json& log) {
  int n = 0;
  for (const json& u : log["units"]) {
    const json rect =
        io::read_sidecar(out / u["dir"].get<std::string>() / "rect" / "rect.json", "rectification");
    n += !rect["fallback"].is_null();
  }
  return n;
}

json pleiades_config(const fs::path& left, const fs::path& right, const fs::path& s2p, int tile) {
  return {{"images", {left.string(), right.string()}},
          {"tiles", {{"size", tile}}},
          {"dsm", {{"like", s2p.string()}, {"aggregation", "mean"}}}};
}

TEST(TilingPleiades, EveryTileSizeAgreesWithS2pAndWithTheOthers) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  ScratchDir dir;
  const ImageF reference = io::read_raster(s2p);
  std::map<int, ImageF> dsms;
  for (int tile : {256, 300, 384, 512, 768, 2048}) {  // 2048: the whole image as one tile
    const std::string name = "tile" + std::to_string(tile);
    const PipelineRun r = run_config(dir.path(), name, pleiades_config(left, right, s2p, tile));
    ASSERT_EQ(r.result.exit_code, 0) << name << ": " << r.result.err;
    if (tile == 2048) {
      EXPECT_EQ(r.log["units"].size(), 1u);
    }
    EXPECT_EQ(fallbacks(dir.path() / name, r.log), 0) << name;
    EXPECT_EQ(r.log["surveys"][0]["range_source"], "matches");
    dsms[tile] = io::read_raster(r.dsm);
    const Comparison c = compare_dsms(dsms[tile], reference);
    std::printf(
        "[ tiles %4d ] %zu units: vs s2p mean %+.3f m, median |d| %.3f, p99 %.3f m, "
        "valid %.1f %% of s2p's, %d retried\n",
        tile, r.log["units"].size(), c.mean, c.median_abs, c.p99_abs, 100 * c.valid_ratio(),
        r.log["tiles"]["retried"].get<int>());
    EXPECT_LT(std::abs(c.mean), 0.05) << name;
    EXPECT_LT(c.p99_abs, 2.0) << name;
    EXPECT_GE(c.valid_ratio(), 0.97) << name;
  }
  for (auto a = dsms.begin(); a != dsms.end(); ++a)
    for (auto b = std::next(a); b != dsms.end(); ++b) {
      const Comparison c = compare_dsms(a->second, b->second);
      EXPECT_LT(c.median_abs, 0.15) << a->first << " vs " << b->first;
      EXPECT_LT(c.p99_abs, 1.5) << a->first << " vs " << b->first;
    }
}

// 20 ROIs with sides of 200-700 px drawn with a fixed seed, in 4 shards that ctest runs side by
// side. Each must either agree with s2p on the cells both have or fail loudly with exit 5:
// never exit 0 with a DSM metres off. The p99 bar is 2.5 m, not the whole image's 2.0: a
// 200-px ROI is mostly border, and our dense matching's p99 against s2p is 1.9 m over the
// whole image and up to 2.1 m in parts of it (measured: ROI 98 109 215 209 gives 2.11 m,
// and agrees with the whole-image DSM to p99 1.41 m); the mean bar catches a wrong range.
class TilingRandomRoi : public ::testing::TestWithParam<int> {};

TEST_P(TilingRandomRoi, AgreesWithS2pOrFailsLoudly) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  ScratchDir dir;
  const ImageF reference = io::read_raster(s2p);
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> side(200, 700);
  std::vector<std::array<int, 4>> rois;
  for (int i = 0; i < 20; ++i) {
    const int w = side(rng), h = side(rng);
    const int x = std::uniform_int_distribution<int>(0, 1024 - w)(rng);
    const int y = std::uniform_int_distribution<int>(0, 1024 - h)(rng);
    rois.push_back({x, y, w, h});
  }
  for (int i = GetParam(); i < 20; i += 4) {
    const auto [x, y, w, h] = rois[i];
    json doc = pleiades_config(left, right, s2p, 512);
    doc["roi"] = {{"x", x}, {"y", y}, {"w", w}, {"h", h}};
    const std::string name = "roi" + std::to_string(i);
    const PipelineRun r = run_config(dir.path(), name, doc);
    ASSERT_TRUE(r.result.exit_code == 0 || r.result.exit_code == 5)
        << name << " exit " << r.result.exit_code << ": " << r.result.err;
    if (r.result.exit_code == 5) {  // loud: the failed units are named
      EXPECT_NE(r.result.err.find("error: unit"), std::string::npos) << r.result.err;
      EXPECT_FALSE(r.log["failed"].empty());
      continue;
    }
    const Comparison c = compare_dsms(io::read_raster(r.dsm), reference);
    std::printf("[ roi %2d     ] %d %d %d %d: %zu common cells, mean %+.3f m, p99 %.3f m\n", i, x,
                y, w, h, c.both, c.mean, c.p99_abs);
    if (c.both < 2000) continue;  // the ROI barely meets s2p's 700-px area: nothing to compare
    EXPECT_LT(std::abs(c.mean), 0.1) << name;
    EXPECT_LT(c.p99_abs, 2.5) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Shards, TilingRandomRoi, ::testing::Values(0, 1, 2, 3));

// The synthetic presets at tile sizes 256 and 512 against their ground truth: no tile falls
// back, and the MAE is no worse than with the whole pair as one tile.
class TilingSynthetic : public ::testing::TestWithParam<std::string> {};

TEST_P(TilingSynthetic, TilesAreAsGoodAsOneTile) {
  ScratchDir dir;
  const std::string preset = GetParam();
  const synth::DatasetSpec spec = synth::preset_spec(preset, 2);
  synth::write_dataset(spec, {dir.path() / "scene", false, false, "plain", "SYN", {}},
                       {"test", "0", "test", "x"}, Execution{});
  const fs::path scene = dir.path() / "scene";
  const json images = {(scene / (spec.views[0].name + ".tif")).string(),
                       (scene / (spec.views[1].name + ".tif")).string()};
  std::map<int, double> mae;
  for (int tile : {2048, 512, 256}) {
    const std::string name = "tile" + std::to_string(tile);
    const PipelineRun r = run_config(dir.path(), name,
                                     {{"images", images},
                                      {"tiles", {{"size", tile}}},
                                      {"dsm", {{"like", (scene / "gt_dsm.tif").string()}}}});
    ASSERT_EQ(r.result.exit_code, 0) << preset << " " << name << ": " << r.result.err;
    EXPECT_EQ(fallbacks(dir.path() / name, r.log), 0) << preset << " " << name;
    const CommandResult eval =
        run_tool("eval-mae", "--pred " + shell_quoted(r.dsm) + " --gt " +
                                 shell_quoted(scene / "gt_dsm.tif") + " -o " +
                                 shell_quoted(dir.path() / (name + ".report.json")) + " --quiet");
    ASSERT_EQ(eval.exit_code, 0) << eval.err;
    mae[tile] = io::read_sidecar(dir.path() / (name + ".report.json"),
                                 "evaluation")["variants"]["raw"]["mae"]
                    .get<double>();
    std::printf("[ %-10s ] tiles %4d: %zu units, raw MAE %.3f m\n", preset.c_str(), tile,
                r.log["units"].size(), mae[tile]);
  }
  // Tiles see less context than the whole pair: a few centimetres is the price, not more.
  EXPECT_LE(mae[512], 1.05 * mae[2048] + 0.03) << preset;
  EXPECT_LE(mae[256], 1.05 * mae[2048] + 0.03) << preset;
}

INSTANTIATE_TEST_SUITE_P(Presets, TilingSynthetic,
                         ::testing::Values("synchronic", "hard", "multidate"));

json synthetic_config(const fs::path& scene) {
  return {{"images", {(scene / "left.tif").string(), (scene / "right.tif").string()}},
          {"tiles", {{"size", 256}}},
          {"dsm", {{"like", (scene / "gt_dsm.tif").string()}}}};
}

fs::path write_synchronic(const fs::path& dir) {
  synth::write_dataset(synth::preset_spec("synchronic"), {dir, false, false, "plain", "SYN", {}},
                       {"test", "0", "test", "x"}, Execution{});
  return dir;
}

// The guard's test hook set for one run of the pipeline.
PipelineRun run_with_tile_shift(const fs::path& dir, const std::string& name, const json& doc,
                                const char* shift) {
  ::setenv("DIASTEREO_TEST_TILE_SHIFT_PX", shift, 1);
  PipelineRun r = run_config(dir, name, doc);
  ::unsetenv("DIASTEREO_TEST_TILE_SHIFT_PX");
  return r;
}

// Every tile's right image moved 150 px (the test hook: a wrong translation), so that the true
// disparities lie below the range: the points pile on its bound, the checks see it, and the
// retry (own matching, the pair's range) puts it right.
TEST(TilingGuard, RangeThatMissesTheSceneIsDetectedAndRetried) {
  ScratchDir dir;
  const fs::path scene = write_synchronic(dir.path() / "scene");
  const PipelineRun r = run_with_tile_shift(dir.path(), "shifted", synthetic_config(scene), "150");
  ASSERT_EQ(r.result.exit_code, 0) << r.result.err;
  ASSERT_EQ(r.log["units"].size(), 4u);
  EXPECT_EQ(r.log["tiles"]["retried"], 4);
  for (const json& u : r.log["units"]) {
    EXPECT_EQ(u["status"], "ok");
    ASSERT_TRUE(u["checks"].contains("retry")) << u.dump();
    EXPECT_FALSE(u["checks"]["first"]["failures"].empty());
    EXPECT_TRUE(u["checks"]["retry"]["failures"].empty()) << u.dump();
    EXPECT_EQ(u["range_source"], "pair range, own matches");
  }
  const PipelineRun plain = run_config(dir.path(), "plain", synthetic_config(scene));
  ASSERT_EQ(plain.result.exit_code, 0) << plain.result.err;
  EXPECT_EQ(plain.log["tiles"]["retried"], 0);
  const Comparison c = compare_dsms(io::read_raster(r.dsm), io::read_raster(plain.dsm));
  EXPECT_LT(c.median_abs, 0.2);
}

// The same shift on the retry too: what the checks cannot fix is reported, exit 5, and no
// unit's points are merged as a success.
TEST(TilingGuard, TileThatFailsTwiceIsReportedAndNotMerged) {
  ScratchDir dir;
  const fs::path scene = write_synchronic(dir.path() / "scene");
  const PipelineRun r =
      run_with_tile_shift(dir.path(), "wrong", synthetic_config(scene), "150:all");
  EXPECT_EQ(r.result.exit_code, 5) << r.result.err;
  EXPECT_NE(r.result.err.find("fails its checks"), std::string::npos) << r.result.err;
  ASSERT_EQ(r.log["failed"].size(), 4u);
  for (const json& u : r.log["units"]) {
    EXPECT_EQ(u["status"], "failed");
    EXPECT_TRUE(u["checks"].contains("retry"));
  }
  EXPECT_FALSE(fs::exists(r.dsm));  // nothing complete to merge
  const json unit = io::read_sidecar(
      dir.path() / "wrong" / r.log["units"][0]["dir"].get<std::string>() / "unit.json", "unit");
  EXPECT_EQ(unit["status"], "failed");
  EXPECT_NE(unit["error"].get<std::string>().find("bounds"), std::string::npos) << unit.dump();
}

// A given altitude range that misses the scene: the matches' range is searched with it, so the
// DSM is right, and a warning says that the two disagree.
TEST(TilingGuard, GivenRangeThatMissesTheSceneIsWidenedByTheMatches) {
  ScratchDir dir;
  const fs::path scene = write_synchronic(dir.path() / "scene");
  json doc = synthetic_config(scene);
  doc["altitude_range"] = {200, 300};  // the scene lies between about -30 and +40 m
  const PipelineRun r = run_config(dir.path(), "given", doc);
  ASSERT_EQ(r.result.exit_code, 0) << r.result.err;
  EXPECT_NE(r.result.err.find("outside the given altitude range"), std::string::npos)
      << r.result.err;
  const PipelineRun plain = run_config(dir.path(), "plain", synthetic_config(scene));
  const Comparison c = compare_dsms(io::read_raster(r.dsm), io::read_raster(plain.dsm));
  EXPECT_LT(c.median_abs, 0.2);
  EXPECT_GT(c.both, 100000u);
}

}  // namespace
}  // namespace diastereo::test
