// Several dates, one ground (issue 33, docs/design/absolute-heights.md): heights that do not
// depend on which image is listed first, and that a reference DEM checks and anchors.
//  - A four-view multidate stack whose FIRST view carries a pointing error, without a DEM: the
//    bundle adjustment (on by default) moves that view, not the others, and listing the views
//    in other orders (the odd one first, last; reversed) changes the fused DSM by nothing
//    that matters; its level stays within 0.3 m of the truth. bench/order_invariance.sh runs
//    all 24 orders.
//  - A single pair whose second view is 0.8 px off along its epipolar direction, with a 30 m
//    DEM made from the ground truth (noise σ 2 m): within 0.3 m of the truth when anchored;
//    with dem_anchoring off the run reports the pair's offset, and fails it beyond the
//    tolerance.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Level {
  double median = NAN;  // median of a − b over the common cells
  double median_abs = NAN;
  std::size_t cells = 0;
};

Level compare(const ImageF& a, const ImageF& b) {
  std::vector<double> d;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::isfinite(a.values()[i]) && std::isfinite(b.values()[i]))
      d.push_back(double(a.values()[i]) - b.values()[i]);
  Level l;
  l.cells = d.size();
  if (d.empty()) return l;
  std::sort(d.begin(), d.end());
  l.median = d[d.size() / 2];
  for (double& v : d) v = std::abs(v);
  std::sort(d.begin(), d.end());
  l.median_abs = d[d.size() / 2];
  return l;
}

// Runs `diastereo run` on a config; returns its exit code and run.json.
std::pair<int, json> run_config(const ScratchDir& scratch, const std::string& name, json config) {
  config["output"] = (scratch.path() / name).string();
  write_text(scratch / (name + ".json"), config.dump());
  const CommandResult r =
      run_tool("diastereo", "run " + shell_quoted(scratch / (name + ".json")) + " --quiet");
  json run = nullptr;
  if (fs::exists(scratch.path() / name / "run.json"))
    run = json::parse(read_text(scratch.path() / name / "run.json"));
  return {r.exit_code, run};
}

TEST(AbsoluteHeight, TheOddImageListedFirstMovesAndNoOrderChangesTheDsm) {
  ScratchDir scratch;
  const fs::path scene = scratch.path() / "scene";
  // View 0 (the first listed) 0.8 px off along its epipolar direction against view 1.
  const CommandResult made =
      run_tool("synth-scene",
               "--preset multidate --views 4 --quiet --view-bias-epipolar 0,1,0.8 "
               "-o " +
                   shell_quoted(scene));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const ImageF gt = io::read_raster(scene / "gt_dsm.tif");
  auto run_order = [&](const std::vector<int>& order) {
    json images = json::array();
    std::string name = "order_";
    for (int k : order) {
      images.push_back((scene / ("view_0" + std::to_string(k + 1) + ".tif")).string());
      name += std::to_string(k);
    }
    const auto [code, run] = run_config(scratch, name,
                                        {{"images", images},
                                         {"pairs", "all"},
                                         {"dsm", {{"like", (scene / "gt_dsm.tif").string()}}}});
    EXPECT_EQ(code, 0) << name;
    return std::pair{io::read_raster(scratch.path() / name / "dsm.tif"), run};
  };
  const auto [first, run] = run_order({0, 1, 2, 3});
  // Bundle adjustment ran by default, and the odd view took the correction: the written bias
  // was about (−0.59, −0.54) px, so its RPC is moved back by about (+0.59, +0.54).
  ASSERT_TRUE(run["bundle_adjustment"].is_object());
  const json& shifts = run["bundle_adjustment"]["images"];
  EXPECT_GT(std::hypot(shifts[0]["dx_px"].get<double>(), shifts[0]["dy_px"].get<double>()), 0.6);
  for (int k = 1; k < 4; ++k)
    EXPECT_LT(std::hypot(shifts[k]["dx_px"].get<double>(), shifts[k]["dy_px"].get<double>()), 0.15)
        << k;
  EXPECT_EQ(run["absolute_height"]["basis"], "relative");
  const Level truth = compare(first, gt);
  std::cout << "order 0123: level vs GT " << truth.median << " m, median |e| " << truth.median_abs
            << " m\n";
  EXPECT_LT(std::abs(truth.median), 0.3);
  // The odd view last, and every view elsewhere (all 24 orders: bench/order_invariance.sh).
  for (const std::vector<int>& order :
       {std::vector<int>{1, 2, 3, 0}, std::vector<int>{3, 2, 1, 0}}) {
    const ImageF other = run_order(order).first;
    const Level l = compare(other, first);
    std::cout << "order " << order[0] << order[1] << order[2] << order[3] << ": median Δ "
              << l.median << " m, median |Δ| " << l.median_abs << " m over " << l.cells
              << " cells\n";
    EXPECT_GT(l.cells, 200000u);
    EXPECT_LT(std::abs(l.median), 0.05);
    EXPECT_LT(l.median_abs, 0.05);
  }
}

// A DEM as a 30 m product of the area would be: the mean height of each 30 m cell (roofs and
// streets together), Gaussian noise of σ 2 m, a frame of two cells around the scene.
fs::path coarse_dem(const ScratchDir& scratch, const fs::path& gt_file) {
  const ImageF gt = io::read_raster(gt_file);
  const io::RasterInfo info = io::raster_info(gt_file);
  const auto& g = *info.geotransform;
  const int f = static_cast<int>(std::lround(30 / g[1])), pad = 2;
  const int w = (gt.width() + f - 1) / f, h = (gt.height() + f - 1) / f;
  std::vector<double> cells;
  ImageF dem(w + 2 * pad, h + 2 * pad);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      double sum = 0;
      int n = 0;
      for (int y = r * f; y < std::min(gt.height(), (r + 1) * f); ++y)
        for (int x = c * f; x < std::min(gt.width(), (c + 1) * f); ++x)
          if (std::isfinite(gt(x, y))) sum += gt(x, y), ++n;
      dem(c + pad, r + pad) = static_cast<float>(n ? sum / n : NAN);
      cells.push_back(n ? sum / n : 0);
    }
  std::sort(cells.begin(), cells.end());
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 2);
  for (int r = 0; r < dem.height(); ++r)
    for (int c = 0; c < dem.width(); ++c) {
      const bool inside = r >= pad && c >= pad && r < h + pad && c < w + pad;
      const double base = inside ? dem(c, r) : cells[cells.size() / 2];
      dem(c, r) = static_cast<float>(base + noise(rng));
    }
  io::WriteOptions o;
  o.geotransform =
      std::array<double, 6>{g[0] - pad * f * g[1], f * g[1], 0, g[3] - pad * f * g[5], 0, f * g[5]};
  o.crs = info.crs_wkt;
  const fs::path out = scratch.path() / "dem30.tif";
  io::write_raster(out, dem, o);
  return out;
}

TEST(AbsoluteHeight, ADemAnchorsASinglePairAndChecksIt) {
  ScratchDir scratch;
  const fs::path scene = scratch.path() / "scene";
  const CommandResult made =
      run_tool("synth-scene", "--preset synchronic --quiet --view-bias-epipolar 1,0,0.8 -o " +
                                  shell_quoted(scene));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const ImageF gt = io::read_raster(scene / "gt_dsm.tif");
  const fs::path dem = coarse_dem(scratch, scene / "gt_dsm.tif");
  const json base = {{"images", {(scene / "left.tif").string(), (scene / "right.tif").string()}},
                     {"dsm", {{"like", (scene / "gt_dsm.tif").string()}}}};
  // Without a DEM: the pair's pointing error is the DSM's.
  const auto [plain_code, plain_run] = run_config(scratch, "plain", base);
  ASSERT_EQ(plain_code, 0);
  const Level plain = compare(io::read_raster(scratch.path() / "plain" / "dsm.tif"), gt);
  EXPECT_GT(std::abs(plain.median), 0.5) << "the bias should show without a DEM";
  EXPECT_EQ(plain_run["absolute_height"]["basis"], "relative");

  json anchored_config = base;
  anchored_config["dem"] = dem.string();
  anchored_config["dem_vertical"] = "ellipsoid";
  const auto [code, run] = run_config(scratch, "anchored", anchored_config);
  ASSERT_EQ(code, 0);
  const Level anchored = compare(io::read_raster(scratch.path() / "anchored" / "dsm.tif"), gt);
  std::cout << "without DEM " << plain.median << " m; anchored " << anchored.median << " m\n";
  EXPECT_LT(std::abs(anchored.median), 0.3);
  EXPECT_EQ(run["absolute_height"]["basis"], "dem");
  EXPECT_TRUE(run["bundle_adjustment"].is_object());  // on by default for two with a DEM
  ASSERT_TRUE(run["surveys"][0]["dem_check"].is_object());
  EXPECT_GT(run["surveys"][0]["dem_check"]["matches"].get<int>(), 100);

  // Checked only: the run reports how far the pair is from the DEM, and with a tolerance
  // below that, fails its units with that reason (exit 5).
  json checked = base;
  checked["dem"] = dem.string();
  checked["dem_vertical"] = "ellipsoid";
  checked["dem_anchoring"] = false;
  const auto [checked_code, checked_run] = run_config(scratch, "checked", checked);
  EXPECT_EQ(checked_code, 0);
  const double offset = checked_run["surveys"][0]["dem_check"]["median_m"].get<double>();
  std::cout << "offset to the DEM, not anchored: " << offset << " m\n";
  EXPECT_LT(offset, -0.5);  // the bias shows: lower than the DEM (the DSM is −0.7 m)
  EXPECT_EQ(checked_run["absolute_height"]["basis"], "dem (checked, not anchored)");
  checked["dem_tolerance_m"] = 0.4;
  const auto [strict_code, strict_run] = run_config(scratch, "strict", checked);
  EXPECT_EQ(strict_code, 5);
  ASSERT_FALSE(strict_run["failed"].empty());
  const std::string reason = strict_run["units"][0]["error"].get<std::string>();
  EXPECT_NE(reason.find("from the DEM"), std::string::npos) << reason;
  EXPECT_NE(reason.find("dem_tolerance_m"), std::string::npos) << reason;
}

// A ROI is the same ground as the whole image: its tiles are windows of the canvas of the
// image-fixed survey block, with the same correction, so its DSM is the whole-image DSM over the
// ROI's cells (median |Δ| ≤ 0.05 m, p99 ≤ 0.5 m; measured 0.000 and 0.000).
// bench/roi_invariance.sh runs 20 seeded ROIs.
TEST(AbsoluteHeightPleiades, ARoiGivesTheWholeImagesHeights) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  ScratchDir scratch;
  const json base = {{"images", {left.string(), right.string()}},
                     {"dsm", {{"like", s2p.string()}}}};
  ASSERT_EQ(run_config(scratch, "whole", base).first, 0);
  const ImageF whole = io::read_raster(scratch.path() / "whole" / "dsm.tif");
  std::mt19937 rng(33);
  for (int k = 0; k < 3; ++k) {
    std::uniform_int_distribution<int> size(200, 700);
    const int w = size(rng), h = size(rng);
    const int x = std::uniform_int_distribution<int>(0, 1024 - w)(rng);
    const int y = std::uniform_int_distribution<int>(0, 1024 - h)(rng);
    json config = base;
    config["roi"] = {{"x", x}, {"y", y}, {"w", w}, {"h", h}};
    const std::string name = "roi_" + std::to_string(k);
    ASSERT_EQ(run_config(scratch, name, config).first, 0) << name;
    const ImageF part = io::read_raster(scratch.path() / name / "dsm.tif");
    std::vector<double> d;
    for (std::size_t i = 0; i < part.size(); ++i)
      if (std::isfinite(part.values()[i]) && std::isfinite(whole.values()[i]))
        d.push_back(std::abs(double(part.values()[i]) - whole.values()[i]));
    ASSERT_GT(d.size(), 20000u) << name;
    std::sort(d.begin(), d.end());
    const double median = d[d.size() / 2], p99 = d[d.size() * 99 / 100];
    std::cout << "ROI " << x << " " << y << " " << w << " " << h << ": median |Δ| " << median
              << " m, p99 " << p99 << " m over " << d.size() << " cells\n";
    EXPECT_LE(median, 0.05) << name;
    EXPECT_LE(p99, 0.5) << name;
  }
}

}  // namespace
}  // namespace diastereo::test
