// monster-infer run as a user runs it, on the synthetic synchronic pair through rpc-rectify,
// with a tiny "network" made here: 9×9 SAD block matching over d in [0, 160) with
// winner-take-all, traced nowhere, just TorchScript. Scored against the exact disparity it
// checks the whole path — rect.json, image reading, the paper's normalisation, padding, the
// sign convention (right pixel = u − d), masking, the raster and the sidecar — plus the centre
// crop and the refusals (exit 3). Without LibTorch the suite is skipped.

#include <gtest/gtest.h>

#if defined(DIASTEREO_WITH_TORCH)

#include <torch/script.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "stereo/disparity_truth.hpp"
#include "support/small_synthetic_pair.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using stereo::test::Accuracy;

const char* kBlockMatcher = R"(
def forward(self, image1, image2):
    left = image1[:, 0:1]
    right = image2[:, 0:1]
    w = left.size(3)
    costs = [torch.conv2d(torch.abs(left - right), self.box, None, [1, 1], [4, 4])]
    for d in range(1, 160):
        shifted = torch.cat([right[:, :, :, 0:1].expand(-1, -1, -1, d), right[:, :, :, 0:w - d]], 3)
        costs.append(torch.conv2d(torch.abs(left - shifted), self.box, None, [1, 1], [4, 4]))
    return torch.argmin(torch.cat(costs, 1), 1, True).float()
)";

std::string metadata(const std::string& extra = "") {
  return R"({"version": 1, "architecture": "monster", "output": "disparity", "iterations": 32,
             "max_disp": 192, "channels": 3, "value_range": [0, 255], "device": "cpu")" +
         extra + "}";
}

std::string save_model(const fs::path& path, const std::string& meta) {
  torch::jit::Module module("BlockMatcher");
  module.register_buffer("box", torch::full({1, 1, 9, 9}, 1.0 / 81));
  module.define(kBlockMatcher);
  torch::jit::ExtraFilesMap extra;
  extra["diastereo.json"] = meta;
  module.save(path.string(), extra);
  return path.string();
}

// The synchronic preset at 256×256 (as the sgm-match tests): range [35.5, 139.4] px.
class MonsterInfer : public OnSmallPair<MonsterInfer> {
 protected:
  static void SetUpTestSuite() {
    OnSmallPair::SetUpTestSuite();
    if (HasFatalFailure()) return;
    const rectify::RectifiedPair pair = rectify::read_rectification(*rect_);
    truth_ = new stereo::test::DisparityTruth(stereo::test::disparity_truth(
        scratch_->path(), "left", "right", epsg_, pair.rectification));
    model_ = new std::string(save_model(scratch_->path() / "block.pt", metadata()));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete truth_;
    OnSmallPair::TearDownTestSuite();
  }

  static CommandResult infer(const std::string& name, const std::string& options,
                             const std::string& model = "") {
    return run_tool("monster-infer", shell_quoted(*rect_) + " --model " +
                                         shell_quoted(model.empty() ? *model_ : model) + " -o " +
                                         shell_quoted(output(name)) + " --device cpu --quiet " +
                                         options);
  }

  inline static stereo::test::DisparityTruth* truth_ = nullptr;
  inline static std::string* model_ = nullptr;
};

std::string sha256sum(const fs::path& file, const fs::path& scratch) {
  const fs::path out = scratch / "sum.txt";
  if (std::system(("sha256sum " + shell_quoted(file) + " > " + shell_quoted(out)).c_str()) != 0)
    return "";
  return read_text(out).substr(0, 64);
}

// Measured (GCC 12, x86-64; deterministic): 92.3% valid, bad-1px 41.2%, median |e| 0.62 px,
// bias within 1 px +0.12 px, spread 0.37 px (since the pair survey: another canvas and range,
// [50, 150] px instead of [35.5, 139.4]; it was 90.3 %, 29.9 %, 0.48 px) — the +0.1 px offset and
// 0.3 px spread every matcher shows on this rendering (docs/sgm-match.md); the outliers are plain
// SAD's (no aggregation, no left-right check). A sign flip makes the median error tens of px; a
// 1-px padding or crop offset moves the median above 0.7 and the bias to about ±0.6.
TEST_F(MonsterInfer, TinyBlockMatcherFindsTheSyntheticDisparity) {
  const CommandResult r = infer("block", "");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ImageF d = io::read_raster(output("block"));
  const Accuracy a = stereo::test::accuracy(d, truth_->visible);
  std::printf(
      "[ block matcher ] %zu GT px: %.1f%% valid; bad-1px %.2f%%, mean |e| %.3f px, median "
      "%.3f px; within 1 px: bias %+.3f, spread %.3f px\n",
      a.samples, 100 * a.valid_fraction(), 100 * a.bad1_rate(), a.mean_abs, a.median_abs,
      a.inlier_bias, a.inlier_spread);
  EXPECT_GT(a.samples, 40000u);
  EXPECT_GT(a.valid_fraction(), 0.8);
  EXPECT_LT(a.median_abs, 0.7);
  EXPECT_LT(a.bad1_rate(), 0.45);
  EXPECT_LT(std::abs(a.inlier_bias), 0.3);

  const nlohmann::json doc = io::read_sidecar(scratch_->path() / "block.json", "disparity");
  EXPECT_EQ(doc["method"], "monster");
  EXPECT_EQ(doc["device"], "cpu");
  EXPECT_EQ(doc["precision"], "fp32");
  EXPECT_EQ(doc["inputs"]["rectification"], "rect/rect.json");
  // The rectification's range, rounded outwards to whole pixels.
  const nlohmann::json rect = io::read_sidecar(*rect_, "rectification");
  EXPECT_EQ(doc["disparity_range"],
            nlohmann::json::array({std::floor(rect["disparity_range"][0].get<double>()),
                                   std::ceil(rect["disparity_range"][1].get<double>())}));
  EXPECT_EQ(doc["model"]["sha256"], sha256sum(*model_, scratch_->path()));
  EXPECT_EQ(doc["model"]["iterations"], 32);
  EXPECT_EQ(doc["tiles"].size(), 1u);
  EXPECT_EQ(doc["crop"]["offset"], nlohmann::json::array({0, 0}));
  EXPECT_EQ(doc["normalization"]["left"]["rule"], "min-max");
  EXPECT_TRUE(doc["warnings"].empty());
  EXPECT_GT(doc["timings_s"]["forward"].get<double>(), 0.0);
  const io::RasterInfo info = io::raster_info(output("block"));
  EXPECT_EQ(info.bands[0].type, io::PixelType::Float32);
  EXPECT_TRUE(info.bands[0].nodata && std::isnan(*info.bands[0].nodata));
}

// Only the centred 192×192 is processed; the disparity keeps the full size, NaN outside, and
// inside agrees with the full run away from the crop's left edge (SAD is local).
TEST_F(MonsterInfer, CentreCropKeepsTheFullSizeAndRecordsTheOffset) {
  ASSERT_EQ(infer("full", "").exit_code, 0);
  const CommandResult r = infer("crop", "--center-crop 192");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ImageF full = io::read_raster(output("full")), crop = io::read_raster(output("crop"));
  ASSERT_EQ(full.width(), crop.width());
  const nlohmann::json doc = io::read_sidecar(scratch_->path() / "crop.json", "disparity");
  const int x0 = doc["crop"]["offset"][0], y0 = doc["crop"]["offset"][1];
  EXPECT_EQ(x0, (full.width() - 192) / 2);
  EXPECT_EQ(y0, (full.height() - 192) / 2);
  std::size_t inside = 0, same = 0;
  for (int y = 0; y < full.height(); ++y)
    for (int x = 0; x < full.width(); ++x) {
      const bool in = x >= x0 && x < x0 + 192 && y >= y0 && y < y0 + 192;
      if (!in) {
        ASSERT_TRUE(std::isnan(crop(x, y))) << x << "," << y;
        continue;
      }
      // The 9×9 windows of the pixel and of its match lie inside the crop.
      if (y < y0 + 4 || y >= y0 + 188 || x >= x0 + 188 || !std::isfinite(full(x, y)) ||
          !std::isfinite(crop(x, y)) || x - full(x, y) < x0 + 4)
        continue;
      ++inside;
      same += crop(x, y) == full(x, y);
    }
  EXPECT_GT(inside, 1000u);
  EXPECT_GT(same, 0.9 * inside);
}

TEST_F(MonsterInfer, MetadataMismatchExitsThree) {
  const fs::path dir = scratch_->path();
  const std::string matcher = save_model(
      dir / "matcher.pt", R"({"version": 1, "architecture": "lightglue", "output": "matches"})");
  const CommandResult a = infer("bad1", "", matcher);
  EXPECT_EQ(a.exit_code, 3) << a.err;
  EXPECT_NE(a.err.find("output"), std::string::npos) << a.err;
  const CommandResult b = infer("bad2", "--iters-check 22");
  EXPECT_EQ(b.exit_code, 3) << b.err;
  EXPECT_NE(b.err.find("iterations"), std::string::npos) << b.err;
  const std::string cuda = save_model(dir / "cuda.pt", metadata(R"(, "device": "cuda")"));
  const CommandResult c = infer("bad3", "", cuda);
  EXPECT_EQ(c.exit_code, 3) << c.err;
  const CommandResult d = infer("bad4", "--batch 2");
  EXPECT_EQ(d.exit_code, 2) << d.err;
  EXPECT_NE(d.err.find("batch 1"), std::string::npos) << d.err;
  EXPECT_EQ(infer("bad5", "--precision fp16").exit_code, 2);
  EXPECT_FALSE(fs::exists(output("bad1")));
  EXPECT_FALSE(fs::exists(dir / "bad2.json"));
}

// The network's reach is a hard limit (docs/monster-infer.md): rect.json's [50, 157.9] px against
// a max_disp of 120 fits after a 44-px shift of the right image, which the output undoes (the
// block matcher then answers as without it); --strict-range refuses the shift; against 60 px
// the range cannot fit and is refused before any forward.
TEST_F(MonsterInfer, DisparityRangeIsBroughtIntoTheNetworksReachOrRefused) {
  const fs::path dir = scratch_->path();
  ASSERT_EQ(infer("reference", "").exit_code, 0);
  const std::string small = save_model(dir / "small.pt", metadata(R"(, "max_disp": 120)"));
  const CommandResult shifted = infer("shifted", "", small);
  ASSERT_EQ(shifted.exit_code, 0) << shifted.err;
  const nlohmann::json doc = io::read_sidecar(dir / "shifted.json", "disparity");
  EXPECT_EQ(doc["range_shift_px"], 44);  // round((50 + 157.9 − 120) / 2): centred in the reach
  EXPECT_EQ(doc["tile_reach_px"], 114);
  ASSERT_EQ(doc["warnings"].size(), 1u);
  EXPECT_NE(doc["warnings"][0].get<std::string>().find("shifted by 44 px"), std::string::npos);
  const ImageF a = io::read_raster(output("reference")), b = io::read_raster(output("shifted"));
  std::size_t both = 0, same = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x)
      if (std::isfinite(a(x, y)) && std::isfinite(b(x, y))) {
        ++both;
        same += std::abs(a(x, y) - b(x, y)) < 1e-3;
      }
  EXPECT_GT(both, static_cast<std::size_t>(0.5 * a.band_size()));
  // 92 % measured: the toy searches a fixed [0, 160) of what it sees, so with the shift its
  // candidates move by 44 px and ambiguous pixels pick other outliers; a wrong shift or a shift
  // not undone would leave almost no pixel equal.
  EXPECT_GT(same, 0.9 * both);

  const CommandResult strict = infer("strict", "--strict-range", small);
  EXPECT_EQ(strict.exit_code, 3) << strict.err;
  const std::string tiny = save_model(dir / "tiny.pt", metadata(R"(, "max_disp": 60)"));
  const CommandResult refused = infer("refused", "", tiny);
  EXPECT_EQ(refused.exit_code, 3) << refused.err;
  EXPECT_NE(refused.err.find("more than the network's reach [0, 60]"), std::string::npos)
      << refused.err;
  EXPECT_NE(refused.err.find("--alt-range"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(output("refused")));
  EXPECT_FALSE(fs::exists(output("strict")));

  // A range that fits the reach once shifted, but whose every match lies left of the image:
  // refused, not an all-NaN disparity.
  nlohmann::json far = io::read_sidecar(*rect_, "rectification");
  far["disparity_range"] = {400.0, 500.0};
  const fs::path far_rect = rect_->parent_path() / "far_rect.json";
  write_text(far_rect, far.dump());
  const CommandResult beyond = run_tool(
      "monster-infer", shell_quoted(far_rect) + " --model " + shell_quoted(*model_) + " -o " +
                           shell_quoted(output("beyond")) + " --device cpu --quiet");
  EXPECT_EQ(beyond.exit_code, 3) << beyond.err;
  EXPECT_NE(beyond.err.find("no pixel can find its match"), std::string::npos) << beyond.err;
  EXPECT_FALSE(fs::exists(output("beyond")));
}

// The driver with "matcher": {"method": "monster"}: the network stage runs in every unit
// (paper warp, the model's range checks) and the chain still gives a DSM of the scene.
TEST_F(MonsterInfer, PipelineRunsTheNetwork) {
  const fs::path dir = scratch_->path();
  const nlohmann::json config = {
      {"images", {(dir / "left.tif").string(), (dir / "right.tif").string()}},
      {"altitude_range", {-40, 60}},
      {"matcher", {{"method", "monster"}, {"model", *model_}, {"device", "cpu"}}},
      {"dsm", {{"like", (dir / "gt_dsm.tif").string()}}},
      {"output", (dir / "pipeline").string()}};
  write_text(dir / "pipeline.json", config.dump());
  CommandResult run =
      run_tool("diastereo", "run " + shell_quoted(dir / "pipeline.json") + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json log = io::read_sidecar(dir / "pipeline" / "run.json", "run");
  ASSERT_EQ(log["units"].size(), 1u);
  const fs::path unit = dir / "pipeline" / log["units"][0]["dir"].get<std::string>();
  const nlohmann::json disp = io::read_sidecar(unit / "disp.json", "disparity");
  EXPECT_EQ(disp["model"]["architecture"], "monster");
  const nlohmann::json rect = io::read_sidecar(unit / "rect" / "rect.json", "rectification");
  EXPECT_EQ(rect["warp"], "paper");
  run = run_tool("eval-mae", "--pred " + shell_quoted(dir / "pipeline" / "dsm.tif") + " --gt " +
                                 shell_quoted(dir / "gt_dsm.tif") + " -o " +
                                 shell_quoted(dir / "pipeline" / "report.json") +
                                 " --quiet --no-align");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = io::read_sidecar(dir / "pipeline" / "report.json", "evaluation");
  // Plain 9x9 SAD without any filtering (outliers: MAE ~5 m, and they mislead the NCC
  // registration, hence --no-align): coarse, but the median shows the chain is right (0.39 m
  // measured; a sign or 1-px offset error gives metres).
  EXPECT_LT(report["variants"]["raw"]["median_abs"].get<double>(), 1.0);
}

// The pipeline refuses too, before any forward: every unit fails for the same reason, so the
// run exits 3 and prints it, not only "partial success".
TEST_F(MonsterInfer, PipelineRefusesARangeBeyondTheNetworksReach) {
  const fs::path dir = scratch_->path();
  const std::string tiny = save_model(dir / "tiny_pipeline.pt", metadata(R"(, "max_disp": 30)"));
  const nlohmann::json config = {
      {"images", {(dir / "left.tif").string(), (dir / "right.tif").string()}},
      {"altitude_range", {-40, 60}},
      {"matcher", {{"method", "monster"}, {"model", tiny}, {"device", "cpu"}}},
      {"output", (dir / "refused_pipeline").string()}};
  write_text(dir / "refused_pipeline.json", config.dump());
  const CommandResult run =
      run_tool("diastereo", "run " + shell_quoted(dir / "refused_pipeline.json") + " --quiet");
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("more than the network's reach [0, 30]"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir / "refused_pipeline" / "dsm.tif"));
}

// The two images rpc-rectify wrote, given as LEFT RIGHT with rect.json's range rounded out, are
// the same problem for the network (the range is inside its reach, so no shift either way): the
// same disparity, byte for byte. And the run maps LibTorch, which startup_test.cpp relies on
// seeing (its witness would miss nothing there).
TEST_F(MonsterInfer, TwoRectifiedImagesRunAsTheirRectJson) {
  ASSERT_EQ(infer("from_rect", "").exit_code, 0);
  const rectify::RectifiedPair pair = rectify::read_rectification(*rect_);
  const int d_min = int(std::floor(pair.rectification.d_min)),
            d_max = int(std::ceil(pair.rectification.d_max));
  const std::string range = std::to_string(d_min) + " " + std::to_string(d_max);
  const CommandResult r =
      run_command("LD_DEBUG=files " + std::string(DIASTEREO_BIN_DIR) + "/monster-infer " +
                  shell_quoted(pair.left_image) + " " + shell_quoted(pair.right_image) +
                  " --range " + range + " --model " + shell_quoted(*model_) + " -o " +
                  shell_quoted(output("from_images")) + " --device cpu --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err.substr(r.err.size() > 2000 ? r.err.size() - 2000 : 0);
  EXPECT_NE(r.err.find("libtorch_cpu"), std::string::npos);
  EXPECT_EQ(read_text(output("from_rect")), read_text(output("from_images")));
  const nlohmann::json doc = io::read_sidecar(scratch_->path() / "from_images.json", "disparity");
  EXPECT_FALSE(doc["inputs"].contains("rectification"));
  EXPECT_EQ(doc["disparity_range"], nlohmann::json({d_min, d_max}));
  // Without a range nothing says where the disparities are: refused before the model loads.
  const CommandResult none =
      run_tool("monster-infer",
               shell_quoted(pair.left_image) + " " + shell_quoted(pair.right_image) + " --model " +
                   shell_quoted(*model_) + " -o " + shell_quoted(output("no_range")) + " --quiet");
  EXPECT_EQ(none.exit_code, 2) << none.err;
  EXPECT_FALSE(fs::exists(output("no_range")));
}

// The runners are a library loaded when the model is (net/runners.hpp): one that is missing, or
// a file that is not one, is a resource error (exit 4) that names it, and nothing is written.
TEST_F(MonsterInfer, AMissingRunnerLibraryIsAResourceError) {
  const auto with_runners = [&](const std::string& library) {
    return run_command("DIASTEREO_TORCH_RUNNERS=" + shell_quoted(library) + " " +
                       std::string(DIASTEREO_BIN_DIR) + "/monster-infer " + shell_quoted(*rect_) +
                       " --model " + shell_quoted(*model_) + " -o " +
                       shell_quoted(output("no_runners")) + " --device cpu --quiet");
  };
  const fs::path missing = scratch_->path() / "nowhere" / "libdiastereo_torch.so";
  CommandResult r = with_runners(missing.string());
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find(missing.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("DIASTEREO_TORCH_RUNNERS"), std::string::npos) << r.err;
  const fs::path not_runners = scratch_->path() / "not_a_library.so";
  write_text(not_runners, "not an ELF file");
  r = with_runners(not_runners.string());
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("cannot load the LibTorch runners"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(output("no_runners")));
}

}  // namespace
}  // namespace diastereo::test

#else

TEST(MonsterInfer, NeedsLibTorch) {
  GTEST_SKIP() << "built without LibTorch (DIASTEREO_WITH_TORCH=OFF): monster-infer only says "
                  "so; nothing to run";
}

#endif
