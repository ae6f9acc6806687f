// dsm-to-disparity run as a user runs it: the GT disparity of a synthetic synchronic pair from
// its GT DSM, against the exact disparities of the xyz rasters (cross-checks the rectification,
// the RPC fit and Algorithm 2 against each other), the NPY training layout, and bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "diastereo/eval/npy.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/small_synthetic_pair.hpp"
#include "support/synthetic_truth.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;

double bilinear(const ImageF& map, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= map.width() || y0 + 1 >= map.height()) return NAN;
  const double fx = u - x0, fy = v - y0;
  return (1 - fy) * ((1 - fx) * map(x0, y0) + fx * map(x0 + 1, y0)) +
         fy * ((1 - fx) * map(x0, y0 + 1) + fx * map(x0 + 1, y0 + 1));
}

double quantile(std::vector<double> v, double q) {
  const std::size_t k = static_cast<std::size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// The synchronic preset, small (128 m, 256×256 views, as the rpc-rectify and sgm-match tests).
class DsmToDisparity : public OnSmallPair<DsmToDisparity> {
 protected:
  static fs::path dir() { return scratch_->path(); }
  static fs::path rect() { return *rect_; }
};

// Non-edge: the left view's xyz heights vary by less than 1 m over the 5×5 pixels around.
bool away_from_edges(const Image<double>& xyz, int x, int y) {
  double lo = INFINITY, hi = -INFINITY;
  for (int j = y - 2; j <= y + 2; ++j)
    for (int i = x - 2; i <= x + 2; ++i) {
      if (i < 0 || j < 0 || i >= xyz.width() || j >= xyz.height()) return false;
      const double h = xyz(i, j, 2);
      if (!std::isfinite(h)) return false;
      lo = std::min(lo, h), hi = std::max(hi, h);
    }
  return hi - lo < 1.0;
}

// A GT disparity map against the exact disparities of the xyz rasters of `scene` (views `left`,
// `right`, the GT DSM `dsm`), through the homographies of its rectification.
struct Agreement {
  std::size_t samples = 0, with_gt = 0, near_edges = 0, near_edges_bad = 0;
  double median_abs = NAN, p90_abs = NAN, signed_median = NAN;
};

Agreement agreement_with_the_exact_disparities(const ImageF& d, const rectify::Rectification& r,
                                               const fs::path& scene, const std::string& left,
                                               const std::string& right, const fs::path& dsm_file,
                                               int epsg) {
  const Truth truth = exact_correspondences(scene, left, right, epsg, 2);
  const Image<double> xyz = io::read_raster_as<double>(scene / (left + ".xyz.tif"));
  // The views see the town past the GT tile; only points over the DSM (1 m inside) can get GT.
  const io::RasterInfo dsm = io::raster_info(dsm_file);
  const std::array<double, 6> g = *dsm.geotransform;
  const auto over_dsm = [&](const Point2& p) {
    const double e = xyz(int(p.x), int(p.y), 0), n = xyz(int(p.x), int(p.y), 1);
    return e > g[0] + 1 && e < g[0] + dsm.width * g[1] - 1 && n < g[3] - 1 &&
           n > g[3] + dsm.height * g[5] + 1;
  };
  Agreement a;
  std::vector<double> errors;  // visible, away from edges
  for (const match::Match& m : truth.pairs) {
    if (!over_dsm(m.left)) continue;
    const Point2 p = r.h_left.apply(m.left);
    if (p.x < 2 || p.y < 2 || p.x > d.width() - 3 || p.y > d.height() - 3) continue;
    const double exact = p.x - r.h_right.apply(m.right).x, gt = bilinear(d, p.x, p.y);
    if (!away_from_edges(xyz, static_cast<int>(m.left.x), static_cast<int>(m.left.y))) {
      // Edges: bilinear lookups mix roof and ground; counted to catch misplaced edges.
      ++a.near_edges;
      a.near_edges_bad += !(std::abs(gt - exact) <= 1);
      continue;
    }
    ++a.samples;
    if (std::isfinite(gt)) errors.push_back(gt - exact);
  }
  a.with_gt = errors.size();
  if (errors.empty()) return a;
  std::vector<double> abs_errors;
  for (double e : errors) abs_errors.push_back(std::abs(e));
  a.median_abs = quantile(abs_errors, 0.5), a.p90_abs = quantile(abs_errors, 0.9);
  a.signed_median = quantile(errors, 0.5);
  std::printf(
      "[ gt disparity ] %zu samples, %.1f%% with GT; |Δ| median %.4f px, p90 %.4f px, "
      "signed median %+.4f px; near edges %zu samples, %.1f%% off by > 1 px or NaN\n",
      a.samples, 100.0 * a.with_gt / a.samples, a.median_abs, a.p90_abs, a.signed_median,
      a.near_edges, 100.0 * a.near_edges_bad / a.near_edges);
  return a;
}

// Measured (GCC 12, x86-64): away from edges median |Δ| 0.0045 px, p90 0.009 px over ~9100
// samples, all with a GT value (the residual is the z-buffer max on slopes); near edges 17.2 %
// of ~2400 samples off by > 1 px or NaN (bilinear lookups across roof edges, as the paper's).
// What each bound catches: an error in D itself (sign, u vs u_R, a half-pixel in how D applies
// the homographies, the wrong RPC or a datum offset) moves the non-edge median by ≥ 0.5 px; a
// half-pixel misplacement of the projected DSM (splat rounding, corner vs centre of the DSM cells)
// only shows at the edges: tried, it gives 22.0 % there (and 0.007 px away from them), hence the 20
// % bound.
TEST_F(DsmToDisparity, AgreesWithTheExactDisparitiesOnVisibleNonEdgePixels) {
  const CommandResult run = run_tool(
      "dsm-to-disparity", shell_quoted(rect()) + " --dsm " + shell_quoted(dir() / "gt_dsm.tif") +
                              " -o " + shell_quoted(dir() / "gt_disp.tif") + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Agreement a = agreement_with_the_exact_disparities(
      io::read_raster(dir() / "gt_disp.tif"), rectify::read_rectification(rect()).rectification,
      dir(), "left", "right", dir() / "gt_dsm.tif", epsg_);
  ASSERT_GT(a.samples, 5000u);
  EXPECT_GT(double(a.with_gt) / a.samples, 0.99);
  EXPECT_LT(a.median_abs, 0.05);
  EXPECT_LT(a.p90_abs, 0.2);
  EXPECT_LT(std::abs(a.signed_median), 0.05);
  EXPECT_LT(double(a.near_edges_bad) / a.near_edges, 0.20);

  const nlohmann::json doc = io::read_sidecar(dir() / "gt_disp.json", "gt_disparity");
  EXPECT_LT(doc["qa"]["dv"]["max_abs"].get<double>(), 0.05);  // synthetic RPCs: rows aligned
  EXPECT_EQ(doc["qa"]["below_range_fraction"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(dir() / "gt_disp.dv.tif"));
}

// scripts/make_dataset.py as a user runs it on a DFC-layout folder: the disparity/ array it
// writes for the synchronic pair, read back from the NPY file, against the exact xyz rasters.
// The same bounds as above, through the paper's warp (uint8 images) and the layout's files.
TEST_F(DsmToDisparity, TheTrainingSetsDisparitiesAgreeWithTheExactXyz) {
  const fs::path dataset = dir() / "dfc", out = dir() / "dataset";
  const std::string aoi = "SYN_009";
  const CommandResult scene =
      run_tool("synth-scene", "--preset synchronic --seed 1 --layout dfc --aoi " + aoi +
                                  " --write-xyz -o " + shell_quoted(dataset / aoi) + " -q");
  ASSERT_EQ(scene.exit_code, 0) << scene.err;
  const CommandResult made = run_command(
      "/usr/bin/python3 " +
      shell_quoted(fs::path(DIASTEREO_SOURCE_DIR) / "scripts" / "make_dataset.py") + " --dataset " +
      shell_quoted(dataset) + " --out " + shell_quoted(out) +
      " --synchronic 1 --diachronic 0 --bin " + shell_quoted(DIASTEREO_BIN_DIR) + " --quiet");
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string left = aoi + "_001_RGB", right = aoi + "_002_RGB";
  const std::string name = left + "-" + right;
  const fs::path npy = out / "disparity" / (name + ".iio");
  ASSERT_TRUE(fs::exists(npy)) << io::read_file(out / "manifest.csv");
  const fs::path rect_json = out / "work" / aoi / name / "rect" / "rect.json";
  const Agreement a = agreement_with_the_exact_disparities(
      eval::read_npy_image(npy), rectify::read_rectification(rect_json).rectification,
      dataset / aoi, left, right, dataset / aoi / (aoi + "_DSM.tif"),
      *io::raster_info(dataset / aoi / (aoi + "_DSM.tif")).epsg);
  ASSERT_GT(a.samples, 5000u);
  EXPECT_GT(double(a.with_gt) / a.samples, 0.99);
  EXPECT_LT(a.median_abs, 0.05);
  EXPECT_LT(std::abs(a.signed_median), 0.05);
}

// The .iio/NPY layout of docs/design/monster-contract.md §5.1: NPY v1.0 float32 H×W×C, npz with
// Hleft/Hright, and the pair listed once in its CSV however often the command runs.
TEST_F(DsmToDisparity, WritesTheTrainingLayout) {
  const fs::path root = dir() / "train";
  for (int i = 0; i < 2; ++i) {
    const CommandResult run =
        run_tool("dsm-to-disparity",
                 shell_quoted(rect()) + " --dsm " + shell_quoted(dir() / "gt_dsm.tif") + " -o " +
                     shell_quoted(dir() / "npy_gt.tif") + " --quiet --format npy --npy-root " +
                     shell_quoted(root) + " --split diachronic --sift-matches 12");
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  const rectify::Rectification r = rectify::read_rectification(rect()).rectification;
  const std::string shape = "(" + std::to_string(r.height) + ", " + std::to_string(r.width);
  for (const char* sub : {"L", "R", "disparity"}) {
    const std::string bytes = io::read_file(root / sub / "left-right.iio");
    ASSERT_GT(bytes.size(), 128u) << sub;
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
    const std::size_t header = 10 + (unsigned char)bytes[8] + 256 * (unsigned char)bytes[9];
    EXPECT_EQ(header % 64, 0u);
    const std::string dict = bytes.substr(10, header - 10);
    EXPECT_NE(dict.find("'descr': '<f4'"), std::string::npos);
    const int channels = std::string(sub) == "disparity" ? 1 : 3;
    EXPECT_NE(dict.find(shape + ", " + std::to_string(channels) + ")"), std::string::npos) << dict;
    EXPECT_EQ(bytes.size(), header + 4u * r.width * r.height * channels);
  }
  const std::string npz = io::read_file(root / "homography" / "left-right.npz");
  EXPECT_EQ(npz.substr(0, 4), std::string("PK\x03\x04", 4));
  EXPECT_NE(npz.find("Hleft.npy"), std::string::npos);
  EXPECT_NE(npz.find("Hright.npy"), std::string::npos);
  EXPECT_EQ(io::read_file(root / "diachronic_pairs.csv"),
            "left_image,right_image,num_sift_matches\nleft.tif,right.tif,12\n");
}

TEST_F(DsmToDisparity, RefusesBadInput) {
  // A DSM without georeferencing and no DFC .txt: exit 3 naming the file.
  const fs::path bare = dir() / "bare.tif";
  io::write_raster(bare, ImageF(8, 8, 1, 1.0f));
  CommandResult run =
      run_tool("dsm-to-disparity", shell_quoted(rect()) + " --dsm " + shell_quoted(bare) + " -o " +
                                       shell_quoted(dir() / "x.tif") + " --quiet");
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("bare.tif"), std::string::npos) << run.err;
  run = run_tool("dsm-to-disparity", shell_quoted(rect()) + " --dsm " +
                                         shell_quoted(dir() / "gt_dsm.tif") +
                                         " -o x.tif --upsample 0");
  EXPECT_EQ(run.exit_code, 2) << run.err;
}

}  // namespace
}  // namespace diastereo::test
