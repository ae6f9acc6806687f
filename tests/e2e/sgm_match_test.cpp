// sgm-match run as a user runs it: a synthetic synchronic pair through rpc-rectify, scored
// against the exact disparity from the scene's xyz rasters, and its failure modes (exit codes
// 2, 3 and 4).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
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

// The synchronic preset, small (128 m, 256×256 views, as the rpc-rectify tests), rectified
// once for all tests of the suite: its range is [35.5, 139.4] px.
class SgmMatch : public OnSmallPair<SgmMatch> {
 protected:
  static void SetUpTestSuite() {
    OnSmallPair::SetUpTestSuite();
    if (HasFatalFailure()) return;
    const rectify::RectifiedPair pair = rectify::read_rectification(*rect_);
    truth_ = new stereo::test::DisparityTruth(stereo::test::disparity_truth(
        scratch_->path(), "left", "right", epsg_, pair.rectification));
  }
  static void TearDownTestSuite() {
    delete truth_;
    OnSmallPair::TearDownTestSuite();
  }

  // Runs sgm-match; the disparity it wrote (empty when it failed).
  static ImageF match(const std::string& name, const std::string& options = "") {
    const CommandResult run =
        run_tool("sgm-match", shell_quoted(*rect_) + " -o " + shell_quoted(output(name)) +
                                  " --quiet " + options);
    EXPECT_EQ(run.exit_code, 0) << options << ": " << run.err;
    return run.exit_code == 0 ? io::read_raster(output(name)) : ImageF();
  }
  static Accuracy score(const ImageF& disparity, const std::string& what) {
    const Accuracy a = stereo::test::accuracy(disparity, truth_->visible);
    std::printf(
        "[ %-14s ] %zu GT px: %.1f%% valid; of those bad-1px %.2f%%, mean |e| %.3f px, "
        "median %.3f px; within 1 px: bias %+.3f, spread %.3f px; %.1f%% of %zu "
        "occluded px NaN\n",
        what.c_str(), a.samples, 100 * a.valid_fraction(), 100 * a.bad1_rate(), a.mean_abs,
        a.median_abs, a.inlier_bias, a.inlier_spread,
        100 * stereo::test::occluded_nan_fraction(disparity, truth_->occluded),
        truth_->occluded.size());
    return a;
  }

  inline static stereo::test::DisparityTruth* truth_ = nullptr;
};

// Thresholds from measurement (GCC 12, x86-64; the run itself is deterministic): defaults give
// 66.4% valid, bad-1px 1.5% of valid, mean |e| 0.33 px, median 0.18 px; MGM 69.7%, 3.2%,
// 0.56 px. The density margin is small (2.4 points: the DSM-chosen filters, speckle 200 px,
// uniqueness 0.95 and the foreground rims (1 point), trade density for fewer wrong matches,
// and the ROI without --roi must be
// what the right image sees at the ground: at the middle of a range reaching the roofs it lost
// 3 points); the error margins (≥ 2.5×) leave room for changes in the synthetic renderer and
// the rectification, not for a broken matcher: without the left-right check the bad-1px rate
// is 13%, and a sign or offset error makes it ~100%. The remaining errors sit at the towers'
// edges and on one dark roof; the invalid third is mostly the left margin, where u − d falls
// outside the right image, and the occlusions.
TEST_F(SgmMatch, AccurateOnTheNonOccludedTruth) {
  const Accuracy a = score(match("default"), "default");
  EXPECT_GT(a.samples, 40000u);
  EXPECT_GT(a.valid_fraction(), 0.64);
  EXPECT_LT(a.bad1_rate(), 0.07);
  EXPECT_LT(a.mean_abs, 1.05);
  EXPECT_LT(a.median_abs, 0.35);
}

TEST_F(SgmMatch, MgmVariantIsAsAccurate) {
  const Accuracy a = score(match("mgm", "--mgm"), "mgm");
  EXPECT_GT(a.valid_fraction(), 0.65);
  EXPECT_LT(a.bad1_rate(), 0.09);
  EXPECT_LT(a.mean_abs, 1.35);
}

// Measured with the other filters at milestone 1's values (they remove occluded pixels too):
// 74% of the GT-occluded pixels are NaN with the check, 33% without it. The truth's
// "occluded" also counts pixels next to tower edges whose right-view point differs by more
// than 0.3 m, which a 1-px tolerance may keep, hence "most", not all.
TEST_F(SgmMatch, LeftRightCheckRemovesMostOccludedPixels) {
  const std::string others = "--uniqueness 1 --speckle-size 25 --speckle-range 1 --lr-tau 1";
  const double checked = stereo::test::occluded_nan_fraction(match("lr", others), truth_->occluded);
  const double unchecked = stereo::test::occluded_nan_fraction(
      match("no-lr", others + " --no-lr-check"), truth_->occluded);
  std::printf("[ occlusions     ] NaN: %.1f%% with the check, %.1f%% without\n", 100 * checked,
              100 * unchecked);
  EXPECT_GT(checked, 0.6);
  EXPECT_LT(unchecked, 0.45);
}

// Sub-pixel refinement lowers the mean error and the bad-1px rate (measured, defaults vs
// --subpixel none: mean 0.70 vs 0.80 px, bad-1px 4.7% vs 6.2%; the fit on S 0.68 px, 3.8%).
// Its precision cannot be scored on this scene: every matcher — OpenCV's SGBM too
// (stereo_bench) — shows a ~0.25 px spread and a +0.1 px offset on the ground within 1 px of
// the truth, although the RPCs and the rectified rows are exact, so the rendering limits it.
// The precision of the fits is tested on exactly shifted textures (tests/stereo/sgm_test.cpp:
// < 0.1 px).
// The filters that compare disparities (LR τ, speckle range) are at 1 px for all four runs:
// at the defaults' 0.5–0.75 px they reject integer disparities far more often than refined
// ones, and the integer run would be scored on another, easier set of pixels. The rim filter
// is off for the same reason: its jump test sees the refined values.
TEST_F(SgmMatch, SubpixelRefinementBeatsIntegerWinnerTakeAll) {
  const std::string filters =
      " --lr-tau 1 --speckle-range 1 --speckle-size 25 --uniqueness 1 --rim-jump 0";
  const Accuracy integer = score(match("wta", "--subpixel none" + filters), "integer WTA");
  for (const std::string options :
       {"--subpixel vfit", "--subpixel parabola", "--subpixel vfit --subpixel-from costs"}) {
    const Accuracy refined = score(match("refined", options + filters), options.substr(11));
    EXPECT_LT(refined.mean_abs, integer.mean_abs) << options;
    EXPECT_LT(refined.bad1_rate(), integer.bad1_rate()) << options;
  }
}

TEST_F(SgmMatch, BitIdenticalWhateverTheThreadCount) {
  for (const std::string options : {"", "--mgm", "--paths 16"}) {
    const ImageF one = match("t1", options + " --threads 1");
    const ImageF two = match("t2", options + " --threads 2");
    const ImageF three = match("t3", options + " --threads 3");
    const ImageU8 c1 = io::read_raster_as<std::uint8_t>(output("t1.conf"));
    const ImageU8 c3 = io::read_raster_as<std::uint8_t>(output("t3.conf"));
    ASSERT_EQ(one.size(), two.size());
    ASSERT_EQ(one.size(), three.size());
    EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << options;
    EXPECT_EQ(0, std::memcmp(one.data(), three.data(), one.size() * sizeof(float))) << options;
    EXPECT_EQ(c1.values(), c3.values()) << options;
  }
}

TEST_F(SgmMatch, WritesConfidenceAndSidecar) {
  const ImageF d = match("sidecar", "--paths 8");
  const ImageU8 conf = io::read_raster_as<std::uint8_t>(output("sidecar.conf"));
  ASSERT_EQ(conf.size(), d.size());
  std::size_t finite = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    finite += std::isfinite(d.data()[i]);
    if (std::isfinite(d.data()[i]))
      EXPECT_LE(conf.data()[i], 8);
    else
      EXPECT_EQ(conf.data()[i], 255);
  }
  const fs::path json = scratch_->path() / "sidecar.json";
  const nlohmann::json doc = io::read_sidecar(json, "disparity");
  EXPECT_EQ(doc["method"], "census-sgm");
  EXPECT_EQ(doc["inputs"]["rectification"], "rect/rect.json");  // relative to the sidecar
  EXPECT_EQ(doc["params"]["paths"], 8);
  EXPECT_EQ(doc["params"]["census"], nlohmann::json::array({5, 5}));
  EXPECT_EQ(doc["params"]["p2"], 32.0);
  EXPECT_EQ(doc["confidence"]["file"], "sidecar.conf.tif");
  // The rectification's range, rounded outwards to whole pixels.
  const nlohmann::json rect = io::read_sidecar(*rect_, "rectification");
  EXPECT_EQ(doc["disparity_range"],
            nlohmann::json::array({std::floor(rect["disparity_range"][0].get<double>()),
                                   std::ceil(rect["disparity_range"][1].get<double>())}));
  EXPECT_NEAR(doc["valid_fraction"].get<double>(), double(finite) / d.size(), 1e-12);
  EXPECT_GT(doc["timings_s"]["aggregation"].get<double>(), 0.0);
  const io::RasterInfo info = io::raster_info(output("sidecar"));
  EXPECT_EQ(info.bands[0].type, io::PixelType::Float32);
  EXPECT_TRUE(info.bands[0].nodata && std::isnan(*info.bands[0].nodata));
}

TEST_F(SgmMatch, NoConfidenceWritesTheSameDisparityAlone) {
  const ImageF with = match("with_conf", "--threads 2");
  const ImageF without = match("without_conf", "--threads 2 --no-confidence");
  ASSERT_EQ(with.size(), without.size());
  EXPECT_EQ(0, std::memcmp(with.data(), without.data(), with.size() * sizeof(float)));
  EXPECT_TRUE(fs::exists(output("with_conf.conf")));
  EXPECT_FALSE(fs::exists(output("without_conf.conf")));
  const nlohmann::json doc = io::read_sidecar(scratch_->path() / "without_conf.json", "disparity");
  EXPECT_TRUE(doc["confidence"].is_null());
  EXPECT_EQ(doc["params"]["confidence"], false);
  // A confidence file asked for with the confidence off is a contradiction, not a silent no-op.
  const CommandResult r = run_tool(
      "sgm-match", shell_quoted(*rect_) + " -o " + shell_quoted(output("both")) +
                       " --no-confidence --confidence " + shell_quoted(output("both_conf")));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(output("both")));
}

TEST_F(SgmMatch, RefusesAboveTheMemoryLimitWithExitFour) {
  const CommandResult r =
      run_tool("sgm-match", shell_quoted(*rect_) + " -o " + shell_quoted(output("big")) +
                                " --memory-limit-mb 8");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("memory_limit_mb 8"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tile"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("narrow"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(output("big")));
  EXPECT_FALSE(fs::exists(scratch_->path() / "big.json"));
}

TEST_F(SgmMatch, BadRectificationSidecarExitsThree) {
  const fs::path bad = scratch_->path() / "bad";
  fs::create_directories(bad);
  const auto expect_three = [&](const std::string& name, const std::string& text,
                                const std::string& says) {
    write_text(bad / name, text);
    const CommandResult r =
        run_tool("sgm-match", shell_quoted(bad / name) + " -o " + shell_quoted(bad / "d.tif"));
    EXPECT_EQ(r.exit_code, 3) << name << ": " << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(bad / "d.tif"));
  };
  expect_three("garbage.json", "{ not json", "garbage.json");
  expect_three("other.json", R"({"schema": "diastereo.dsm", "schema_version": 1})", "other.json");
  nlohmann::json doc = nlohmann::json::parse(read_text(*rect_));
  doc.erase("outputs");
  expect_three("truncated.json", doc.dump(), "truncated.json");
  doc = nlohmann::json::parse(read_text(*rect_));
  doc["outputs"]["left"] = "missing.tif";
  expect_three("missing.json", doc.dump(), "missing.tif");
}

TEST_F(SgmMatch, UsageErrorsExitTwo) {
  for (const std::string options :
       {"--census 4 4", "--paths 16 --mgm", "--p1 40 --p2 8", "--uniqueness 0"}) {
    const CommandResult r = run_tool(
        "sgm-match", shell_quoted(*rect_) + " -o " + shell_quoted(output("usage")) + " " + options);
    EXPECT_EQ(r.exit_code, 2) << options << ": " << r.err;
  }
}

// ---------------------------------------------------------------------------------------------
// Any rectified pair: LEFT RIGHT --range instead of rect.json (docs/sgm-match.md).

// rect.json's range as sgm-match rounds it: "[floor(d_min), ceil(d_max)]".
std::string rect_range(const fs::path& rect) {
  const rectify::Rectification r = rectify::read_rectification(rect).rectification;
  return std::to_string(int(std::floor(r.d_min))) + " " + std::to_string(int(std::ceil(r.d_max)));
}

fs::path rectified(const fs::path& rect, const char* side) {
  const rectify::RectifiedPair pair = rectify::read_rectification(rect);
  return side == std::string("left") ? pair.left_image : pair.right_image;
}

CommandResult match_images(const fs::path& left, const fs::path& right, const fs::path& out,
                           const std::string& options) {
  return run_tool("sgm-match", shell_quoted(left) + " " + shell_quoted(right) + " -o " +
                                   shell_quoted(out) + " --quiet " + options);
}

bool same_bytes(const fs::path& a, const fs::path& b) {
  return read_text(a) == read_text(b);
}

// The two images rpc-rectify wrote, given as LEFT RIGHT with rect.json's range, are the same
// matching problem: the same disparity and confidence, byte for byte, and a sidecar without
// rect.json among its inputs.
TEST_F(SgmMatch, TwoRectifiedImagesMatchAsTheirRectJson) {
  match("from_rect");
  const CommandResult r = match_images(rectified(*rect_, "left"), rectified(*rect_, "right"),
                                       output("from_images"), "--range " + rect_range(*rect_));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(same_bytes(output("from_rect"), output("from_images")));
  EXPECT_TRUE(same_bytes(scratch_->path() / "from_rect.conf.tif",
                         scratch_->path() / "from_images.conf.tif"));
  const nlohmann::json doc = io::read_sidecar(scratch_->path() / "from_images.json", "disparity");
  EXPECT_FALSE(doc["inputs"].contains("rectification"));
  EXPECT_TRUE(doc["inputs"].contains("left_image"));
  EXPECT_EQ(doc["params"]["band"], "mean");
  // The range is the one asked for: a narrower one changes the result.
  ASSERT_EQ(match_images(rectified(*rect_, "left"), rectified(*rect_, "right"), output("narrow"),
                         "--range 80 100")
                .exit_code,
            0);
  EXPECT_FALSE(same_bytes(output("from_rect"), output("narrow")));

  // Scored against a GT in another dataset's convention (-999 for none, right pixel at u + d),
  // here the disparity itself written that way: exact once eval-disparity is told both.
  ImageF gt = io::read_raster(output("from_images"));
  for (float& v : gt.values()) v = std::isfinite(v) ? -v : -999.0f;
  io::WriteOptions undeclared;
  undeclared.nodata = 1e30;
  io::write_raster(output("us3d_gt"), gt, undeclared);
  const auto epe = [&](const std::string& options) {
    const fs::path report = scratch_->path() / "score.json";
    const CommandResult e =
        run_tool("eval-disparity", "--pred " + shell_quoted(output("from_images")) + " --gt " +
                                       shell_quoted(output("us3d_gt")) + " -o " +
                                       shell_quoted(report) + " --quiet " + options);
    EXPECT_EQ(e.exit_code, 0) << e.err;
    return nlohmann::json::parse(read_text(report))["global"];
  };
  const nlohmann::json told = epe("--gt-nodata -999 --gt-sign negated");
  EXPECT_EQ(told["epe"].get<double>(), 0.0);
  EXPECT_EQ(told["good1"].get<double>(), 1.0);
  EXPECT_GT(epe("")["epe"].get<double>(), 50.0);  // as it is: signs and -999 all wrong
}

// A three-band pair [v, 2v, noise]: census sees only the order of values, so band 1 and band 2
// are the grey pair's problem exactly (the same bytes), while the mean, which the noise band
// disturbs, is not.
TEST_F(SgmMatch, MultibandPairMatchesTheMeanOrTheBandAskedFor) {
  match("grey");
  const auto three_bands = [&](const char* side) {
    const ImageF grey = io::read_raster(rectified(*rect_, side));
    ImageF rgb(grey.width(), grey.height(), 3);
    for (int y = 0; y < grey.height(); ++y)
      for (int x = 0; x < grey.width(); ++x) {
        rgb(x, y, 0) = grey(x, y);
        rgb(x, y, 1) = 2 * grey(x, y);
        rgb(x, y, 2) = std::isfinite(grey(x, y)) ? float((x * 7919 + y * 104729) % 997) : NAN;
      }
    const fs::path path = scratch_->path() / (std::string("rgb_") + side + ".tif");
    io::write_raster(path, rgb);
    return path;
  };
  const fs::path left = three_bands("left"), right = three_bands("right");
  const std::string range = "--range " + rect_range(*rect_);
  for (const char* band : {"1", "2"}) {
    const fs::path out = scratch_->path() / (std::string("band") + band + ".tif");
    ASSERT_EQ(match_images(left, right, out, range + " --band " + band).exit_code, 0);
    EXPECT_TRUE(same_bytes(output("grey"), out)) << "band " << band;
  }
  ASSERT_EQ(match_images(left, right, output("mean"), range).exit_code, 0);
  EXPECT_FALSE(same_bytes(output("grey"), output("mean")));
  const CommandResult r = match_images(left, right, output("band4"), range + " --band 4");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("band 4"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(output("band4")));
}

// No data in the inputs: a declared nodata, or --nodata for a file that declares none, is no
// data (NaN disparity there); without either the same values are matched as pixels.
TEST_F(SgmMatch, NodataOfAnImagePairIsHonoured) {
  ImageF left = io::read_raster(rectified(*rect_, "left"));
  const int x0 = left.width() / 2, y0 = left.height() / 2;
  for (int y = y0; y < y0 + 40; ++y)
    for (int x = x0; x < x0 + 40; ++x) left(x, y) = -5;  // a value no pixel of the scene has
  io::WriteOptions declared;
  declared.nodata = -5;
  const fs::path with_nodata = scratch_->path() / "left_nodata.tif";
  const fs::path without = scratch_->path() / "left_plain.tif";
  io::write_raster(with_nodata, left, declared);
  io::WriteOptions none;
  none.nodata = 1e30;  // declared, but no pixel has it
  io::write_raster(without, left, none);
  const fs::path right = rectified(*rect_, "right");
  const std::string range = "--range " + rect_range(*rect_);
  const auto nan_in_block = [&](const fs::path& disparity) {
    const ImageF d = io::read_raster(disparity);
    int nan = 0;
    for (int y = y0 + 4; y < y0 + 36; ++y)
      for (int x = x0 + 4; x < x0 + 36; ++x) nan += !std::isfinite(d(x, y));
    return nan / (32.0 * 32.0);
  };
  ASSERT_EQ(match_images(with_nodata, right, output("declared"), range).exit_code, 0);
  EXPECT_EQ(nan_in_block(output("declared")), 1.0);
  ASSERT_EQ(match_images(without, right, output("given"), range + " --nodata -5").exit_code, 0);
  EXPECT_EQ(nan_in_block(output("given")), 1.0);
  EXPECT_TRUE(same_bytes(output("declared"), output("given")));
  ASSERT_EQ(match_images(without, right, output("plain"), range).exit_code, 0);
  EXPECT_FALSE(same_bytes(output("declared"), output("plain")));  // the block was matched
  // A mask over the block (--left-mask, docs/masks.md) is the same no data.
  ImageU8 block(left.width(), left.height(), 1, 0);
  for (int y = y0; y < y0 + 40; ++y)
    for (int x = x0; x < x0 + 40; ++x) block(x, y) = 1;
  const fs::path mask = scratch_->path() / "block_mask.tif";
  io::write_raster(mask, block);
  ASSERT_EQ(
      match_images(without, right, output("masked"), range + " --left-mask " + shell_quoted(mask))
          .exit_code,
      0);
  EXPECT_TRUE(same_bytes(output("declared"), output("masked")));
}

TEST_F(SgmMatch, AnImagePairIsRefusedWhenItIsNotOne) {
  const fs::path left = rectified(*rect_, "left");
  const fs::path small = scratch_->path() / "small.tif";
  io::write_raster(small, ImageF(100, 80, 1, 1.f));
  const auto expect = [&](const std::string& args, int code, const std::string& says) {
    const CommandResult r =
        run_tool("sgm-match", args + " --quiet -o " + shell_quoted(output("refused")));
    EXPECT_EQ(r.exit_code, code) << args << ": " << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one error: line
    EXPECT_FALSE(fs::exists(output("refused")));
  };
  expect(shell_quoted(left) + " " + shell_quoted(small) + " --range 0 10", 3, "one size");
  expect(shell_quoted(left) + " " + shell_quoted(left), 2, "--range MIN MAX");
  expect(shell_quoted(left) + " --range 0 10", 2, "is an image, not a rect.json");
  expect(shell_quoted(left) + " " + shell_quoted(left) + " --range 10 0", 2, "MIN");
}

}  // namespace
}  // namespace diastereo::test
