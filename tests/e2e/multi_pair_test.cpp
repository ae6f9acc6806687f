// Several images with their own pointing errors (issue 16): a synthetic multidate stack of four
// views, each view but the first with an RPC bias of 0.5–0.8 px, every pair run. Without a
// correction the pairs disagree by about a metre; bundle adjustment makes them agree, and the
// fused DSM beats the best single pair on that pair's own cells. bench/multi_pair.sh measures
// the same stack (docs/bundle-adjust.md, "Measured").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rpc/json.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kBiases[4][2] = {{0, 0}, {0.6, -0.4}, {-0.5, 0.5}, {0.3, 0.7}};

fs::path biased_stack(const ScratchDir& scratch) {
  const fs::path plain = scratch.path() / "plain", scene = scratch.path() / "scene";
  CommandResult r = run_tool(
      "synth-scene", "--preset multidate --views 4 --seed 2 --quiet -o " + shell_quoted(plain));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  json spec = json::parse(read_text(plain / "scene.json"))["params"];
  for (int k = 0; k < 4; ++k) {
    spec["views"][k]["rpc_bias_x_px"] = kBiases[k][0];
    spec["views"][k]["rpc_bias_y_px"] = kBiases[k][1];
  }
  write_text(scratch / "spec.json", spec.dump());
  r = run_tool("synth-scene", "--scene " + shell_quoted(scratch / "spec.json") + " --quiet -o " +
                                  shell_quoted(scene));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return scene;
}

json run_all_pairs(const ScratchDir& scratch, const fs::path& scene, const std::string& name,
                   bool bundle, bool reg, int* exit_code) {
  json images = json::array();
  for (int k = 1; k <= 4; ++k)
    images.push_back((scene / ("view_0" + std::to_string(k) + ".tif")).string());
  const json doc = {{"images", images},
                    {"pairs", "all"},
                    {"bundle_adjust", bundle},
                    {"dsm", {{"like", (scene / "gt_dsm.tif").string()}, {"register_heights", reg}}},
                    {"output", (scratch.path() / name).string()}};
  write_text(scratch / (name + ".json"), doc.dump());
  const CommandResult r =
      run_tool("diastereo", "run " + shell_quoted(scratch / (name + ".json")) + " --quiet");
  *exit_code = r.exit_code;
  return json::parse(read_text(scratch.path() / name / "run.json"));
}

// Median and largest |median Δh| over every pair of pairs, before registration.
std::array<double, 2> disagreement(const json& run) {
  std::vector<double> d;
  for (const json& a : run["pair_agreement"]["agreement_before"])
    d.push_back(std::abs(a["median_m"].get<double>()));
  std::sort(d.begin(), d.end());
  return {d[d.size() / 2], d.back()};
}

double mae_on(const ImageF& pred, const ImageF& gt, const ImageF& mask) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (std::isfinite(pred.values()[i]) && std::isfinite(gt.values()[i]) &&
        std::isfinite(mask.values()[i]))
      sum += std::abs(pred.values()[i] - gt.values()[i]), ++n;
  return n ? sum / n : INFINITY;
}

TEST(MultiPair, BundleAdjustmentMakesThePairsAgreeAndTheFusionBeatsTheBestPair) {
  ScratchDir scratch;
  const fs::path scene = biased_stack(scratch);
  int code = 0;
  const json raw = run_all_pairs(scratch, scene, "raw", false, false, &code);
  EXPECT_TRUE(code == 0 || code == 5) << code;  // a pair may fail: its RPCs disagree too much
  const auto [raw_median, raw_max] = disagreement(raw);
  std::cout << "no correction: median |median dh| " << raw_median << " m, largest " << raw_max
            << " m\n";
  EXPECT_GT(raw_median, 0.5);  // measured 1.03 m

  const json ba = run_all_pairs(scratch, scene, "ba", true, true, &code);
  ASSERT_EQ(code, 0);
  const auto [ba_median, ba_max] = disagreement(ba);
  std::cout << "bundle adjusted: median |median dh| " << ba_median << " m, largest " << ba_max
            << " m\n";
  EXPECT_LT(ba_median, 0.1);  // measured 0.070 m
  EXPECT_LT(ba_max, 0.2);     // measured 0.171 m
  ASSERT_EQ(ba["bundle_adjustment"]["images"].size(), 4u);
  const json resolved = json::parse(read_text(scratch.path() / "ba" / "config.resolved.json"));
  EXPECT_EQ(resolved["bundle_adjust"], false);  // the correction is in the RPCs it names
  EXPECT_EQ(resolved["bundle_adjusted"], true);
  EXPECT_NE(resolved["images"][3]["rpc"].get<std::string>().find("bundle/03_view_04.rpc.json"),
            std::string::npos);

  // Each pair alone, from its own units' clouds: the best one, and the fused DSM on its cells.
  const ImageF gt = io::read_raster(scene / "gt_dsm.tif");
  double best = INFINITY;
  ImageF best_dsm;
  for (const fs::directory_entry& pair : fs::directory_iterator(scratch.path() / "ba" / "pairs")) {
    std::string clouds;
    for (const fs::directory_entry& unit : fs::directory_iterator(pair.path()))
      if (fs::exists(unit.path() / "cloud.json"))
        clouds += (clouds.empty() ? "" : ",") + (unit.path() / "cloud.json").string();
    const fs::path out = scratch.path() / (pair.path().filename().string() + ".tif");
    const CommandResult r =
        run_tool("rasterize-dsm", shell_quoted(clouds) + " -o " + shell_quoted(out) +
                                      " --aggregation mean --like " +
                                      shell_quoted(scene / "gt_dsm.tif") + " -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ImageF dsm = io::read_raster(out);
    const double mae = mae_on(dsm, gt, dsm);
    if (mae < best) best = mae, best_dsm = dsm;
  }
  const ImageF fused_dsm = io::read_raster(scratch.path() / "ba" / "dsm.tif");
  const ImageF raw_dsm = io::read_raster(scratch.path() / "raw" / "dsm.tif");
  const double fused = mae_on(fused_dsm, gt, best_dsm);
  const double unregistered = mae_on(raw_dsm, gt, best_dsm);
  // On every cell both fused DSMs have, not only the best pair's (where the median of six
  // offset pairs already cancels most of their offsets).
  const double fused_common = mae_on(fused_dsm, gt, raw_dsm);
  const double unregistered_common = mae_on(raw_dsm, gt, fused_dsm);
  std::cout << "best pair MAE " << best << " m; on its cells: fused " << fused
            << " m, fused without correction " << unregistered
            << " m; on the cells of both fused DSMs: " << fused_common << " against "
            << unregistered_common << " m\n";
  EXPECT_LT(fused, best);
  EXPECT_GT(unregistered_common, fused_common);
}

// img_02's RPC with its image coordinates moved by (dx, dy): a third "image" of the real
// Pléiades pair with a known pointing error.
fs::path shifted_rpc(const ScratchDir& scratch, const fs::path& image, double dx, double dy) {
  rpc::RpcModel m = rpc::read_rpc_from_raster(image);
  m.col_offset += dx, m.row_offset += dy;
  const fs::path path = scratch.path() / "img_02_shifted.rpc.json";
  write_text(path, rpc::to_json(m).dump());
  return path;
}

TEST(MultiPairPleiades, BundleAdjustmentRecoversAHalfPixelPointingError) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  ScratchDir scratch;
  const fs::path biased = shifted_rpc(scratch, right, 0.5, 0);
  const CommandResult r = run_tool(
      "bundle-adjust", shell_quoted(left) + " " + shell_quoted(right) + " " + shell_quoted(right) +
                           " --rpc - - " + shell_quoted(biased) + " --roi 150 150 700 700 -o " +
                           shell_quoted(scratch / "ba") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json report = io::read_sidecar(scratch / "ba" / "bundle.json", "bundle");
  const json& images = report["images"];
  // The shifted copy must move 0.5 px less than the real img_02 (measured: −1.224 and −0.724;
  // the pair itself has a 0.72 px relative pointing error across the track).
  const double ddx = images[2]["dx_px"].get<double>() - images[1]["dx_px"].get<double>();
  const double ddy = images[2]["dy_px"].get<double>() - images[1]["dy_px"].get<double>();
  std::cout << "img_02 shift " << images[1]["dx_px"] << ", " << images[1]["dy_px"]
            << "; the copy moved by " << ddx << ", " << ddy << " more\n";
  EXPECT_NEAR(ddx, -0.5, 0.05);
  EXPECT_NEAR(ddy, 0.0, 0.05);
  EXPECT_LT(report["rms_after_px"].get<double>(), 0.1);  // measured 0.048 (0.357 before)
  EXPECT_GT(report["tracks"]["three_images_or_more"].get<int>(), 500);
  const CommandResult info =
      run_tool("rpc-info", shell_quoted(scratch / "ba" / "02_img_02.rpc.json"));
  EXPECT_NE(info.out.find("Correction:"), std::string::npos) << info.out;
}

// The copy's RPC 0.5 px off along the track puts its pair 0.94 m above the real one; registration
// brings the fused DSM back to the single pair's agreement with s2p's DSM (−0.04 m, MAE 0.285 m
// on the ROI); without it the fused DSM is 0.42 m high. The mechanics of registration alone:
// no bundle adjustment, the first pair's level (the defaults correct the copy instead, below).
TEST(MultiPairPleiades, RegistrationRemovesTheHeightOffsetOfAPair) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  ScratchDir scratch;
  const fs::path biased = shifted_rpc(scratch, right, 0, 0.5);
  const ImageF theirs = io::read_raster(s2p);
  auto run = [&](bool reg) {
    const json doc = {
        {"images",
         {left.string(), right.string(), {{"image", right.string()}, {"rpc", biased.string()}}}},
        {"roi", {{"x", 150}, {"y", 150}, {"w", 700}, {"h", 700}}},
        {"bundle_adjust", false},
        {"dsm", {{"like", s2p.string()}, {"register_heights", reg}, {"register_level", "first"}}},
        {"output", "out"}};
    write_text(scratch / "config.json", doc.dump());
    const CommandResult r =
        run_tool("diastereo", "run " + shell_quoted(scratch / "config.json") + " --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(read_text(scratch.path() / "out" / "run.json"));
  };
  const json registered = run(true);
  const double offset = registered["pair_agreement"]["offsets"][1]["offset_m"].get<double>();
  ImageF ours = io::read_raster(scratch.path() / "out" / "dsm.tif");
  double sum = 0, sum_abs = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < ours.size(); ++i)
    if (std::isfinite(ours.values()[i]) && std::isfinite(theirs.values()[i])) {
      const double d = ours.values()[i] - theirs.values()[i];
      sum += d, sum_abs += std::abs(d), ++n;
    }
  std::cout << "pair offset " << offset << " m; fused vs s2p: mean " << sum / n << " m, MAE "
            << sum_abs / n << " m\n";
  EXPECT_NEAR(offset, 0.94, 0.15);
  EXPECT_LT(std::abs(sum / n), 0.1);  // measured -0.044 m
  EXPECT_LT(sum_abs / n, 0.32);
  run(false);  // the units are reused: only the merge changes
  ours = io::read_raster(scratch.path() / "out" / "dsm.tif");
  sum = 0, n = 0;
  for (std::size_t i = 0; i < ours.size(); ++i)
    if (std::isfinite(ours.values()[i]) && std::isfinite(theirs.values()[i]))
      sum += ours.values()[i] - theirs.values()[i], ++n;
  EXPECT_GT(sum / n, 0.3);  // measured 0.42 m
}

// The same biased copy listed FIRST (issue 33): with `first` it hands its pair's level (0.94 m
// high) to the fused DSM. The defaults (bundle adjustment on for three images, no image held
// fixed; the consensus level) correct the odd image instead: the fused DSM stays near the real
// pair's level (its agreement with s2p: −0.04 m; measured +0.19 m, the least correction also
// moving img_02 a little), and listing the copy last changes it by less than 0.05 m.
TEST(MultiPairPleiades, AnOddImageListedFirstDoesNotSetTheLevel) {
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p, "pleiades_pair/s2p_dsm.tif");
  ScratchDir scratch;
  const fs::path biased = shifted_rpc(scratch, right, 0, 0.5);
  const ImageF theirs = io::read_raster(s2p);
  const json copy = {{"image", right.string()}, {"rpc", biased.string()}};
  auto level = [&](const std::string& name, const json& images, const json& pairs, bool defaults) {
    json doc = {{"images", images},
                {"pairs", pairs},
                {"roi", {{"x", 150}, {"y", 150}, {"w", 700}, {"h", 700}}},
                {"dsm", {{"like", s2p.string()}}},
                {"output", (scratch.path() / name).string()}};
    if (!defaults) doc["bundle_adjust"] = false, doc["dsm"]["register_level"] = "first";
    write_text(scratch / (name + ".json"), doc.dump());
    const CommandResult r =
        run_tool("diastereo", "run " + shell_quoted(scratch / (name + ".json")) + " --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const ImageF ours = io::read_raster(scratch.path() / name / "dsm.tif");
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < ours.size(); ++i)
      if (std::isfinite(ours.values()[i]) && std::isfinite(theirs.values()[i]))
        sum += ours.values()[i] - theirs.values()[i], ++n;
    return sum / n;
  };
  // The copy and img_02 are one image: their pair has no base, so each is paired with img_01.
  const double first_old =
      level("first", {copy, left.string(), right.string()}, {{0, 1}, {1, 2}}, false);
  const double first =
      level("copy_first", {copy, left.string(), right.string()}, {{0, 1}, {1, 2}}, true);
  const double last =
      level("copy_last", {left.string(), right.string(), copy}, {{0, 1}, {2, 0}}, true);
  std::cout << "fused vs s2p, mean: copy first with the old defaults " << first_old
            << " m, copy first " << first << " m, copy last " << last << " m\n";
  EXPECT_GT(first_old, 0.5);  // the copy's pair, 0.94 m high, set the level
  EXPECT_LT(std::abs(first), 0.25);
  EXPECT_LT(std::abs(first), first_old / 3);
  EXPECT_LT(std::abs(first - last), 0.05);
}

}  // namespace
}  // namespace diastereo::test
