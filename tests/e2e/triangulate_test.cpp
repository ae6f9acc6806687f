// triangulate run as a user runs it. On a synthetic pair the disparity is the exact one (from
// the scene's xyz rasters through rect.json), so the heights must be the scene's own; bad input
// gets exit code 3 and no output.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/ply.hpp"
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

double quantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[std::size_t(p * (v.size() - 1))];
}

// The scene point seen at left pixel `p`, bilinear in the xyz raster; NaN unless the four
// pixels around lie on one surface (no building edge in between).
bool scene_point(const Image<double>& xyz, const Point2& p, double out[3]) {
  const int x0 = int(std::floor(p.x)), y0 = int(std::floor(p.y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= xyz.width() || y0 + 1 >= xyz.height()) return false;
  double lo = INFINITY, hi = -INFINITY;
  for (int k = 0; k < 4; ++k) {
    const double z = xyz(x0 + k % 2, y0 + k / 2, 2);
    lo = std::min(lo, z), hi = std::max(hi, z);
  }
  if (!(hi - lo < 0.05)) return false;
  const double fx = p.x - x0, fy = p.y - y0;
  for (int b = 0; b < 3; ++b)
    out[b] = (1 - fy) * ((1 - fx) * xyz(x0, y0, b) + fx * xyz(x0 + 1, y0, b)) +
             fy * ((1 - fx) * xyz(x0, y0 + 1, b) + fx * xyz(x0 + 1, y0 + 1, b));
  return true;
}

// The synchronic preset, small, rectified once; the exact disparity of every rectified pixel
// whose scene point both views see, and that point.
class Triangulate : public OnSmallPair<Triangulate> {
 protected:
  static void SetUpTestSuite() {
    OnSmallPair::SetUpTestSuite();
    if (HasFatalFailure()) return;
    make_exact_disparity(scratch_->path());
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete disparity_;
    OnSmallPair::TearDownTestSuite();
  }

  static void make_exact_disparity(const fs::path& dir) {
    const fs::path rect = dir / "rect" / "rect.json";
    const rectify::Rectification r = rectify::read_rectification(rect).rectification;
    const Image<double> xl = io::read_raster_as<double>(dir / "left.xyz.tif");
    const Image<double> xr = io::read_raster_as<double>(dir / "right.xyz.tif");
    const rpc::RpcModel right_rpc = true_rpc(dir, "right");
    const io::CrsTransform to_lonlat("EPSG:" + std::to_string(epsg_), "EPSG:4326");
    const Homography left_inverse = r.h_left.inverse();
    ImageF disparity(r.width, r.height, 1, NAN);
    truth_ = new Image<double>(r.width, r.height, 3, NAN);
    for (int v = 0; v < r.height; ++v)
      for (int u = 0; u < r.width; ++u) {
        double X[3];
        if (!scene_point(xl, left_inverse.apply({double(u), double(v)}), X)) continue;
        double lon = X[0], lat = X[1];
        to_lonlat.forward(lon, lat);
        const Point2 qr = rpc::project(right_rpc, {lon, lat, X[2]});
        const int c = int(std::lround(qr.x)), w = int(std::lround(qr.y));
        if (c < 0 || w < 0 || c >= xr.width() || w >= xr.height()) continue;
        if (std::hypot(xr(c, w, 0) - X[0], xr(c, w, 1) - X[1], xr(c, w, 2) - X[2]) > 0.3)
          continue;  // the right view sees something else there
        disparity(u, v) = static_cast<float>(u - r.h_right.apply(qr).x);
        for (int b = 0; b < 3; ++b) (*truth_)(u, v, b) = X[b];
      }
    disparity_ = new fs::path(dir / "rect" / "disp.tif");
    io::write_raster(*disparity_, disparity);
    io::write_sidecar(io::sidecar_path_for(*disparity_),
                      io::make_sidecar("disparity", {"test", "0", "test", ""},
                                       {{"rectification", "rect.json"}}, nlohmann::json::object()));
  }

  static fs::path out(const std::string& name) { return scratch_->path() / "out" / name; }

  static inline fs::path* disparity_ = nullptr;
  static inline Image<double>* truth_ = nullptr;
};

TEST_F(Triangulate, HeightsAndPointsAreTheSceneOnes) {
  const CommandResult run =
      run_tool("triangulate", shell_quoted(io::sidecar_path_for(*disparity_)) + " -o " +
                                  shell_quoted(out("height.tif")) + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const ImageF height = io::read_raster(out("height.tif"));
  std::vector<double> dh;
  std::size_t truth_pixels = 0;
  for (int v = 0; v < height.height(); ++v)
    for (int u = 0; u < height.width(); ++u) {
      if (!std::isfinite((*truth_)(u, v, 2))) continue;
      ++truth_pixels;
      if (std::isfinite(height(u, v))) dh.push_back(std::abs(height(u, v) - (*truth_)(u, v, 2)));
    }
  ASSERT_GT(truth_pixels, 20000u);
  EXPECT_GT(dh.size(), 0.99 * truth_pixels);  // within 1 px of the epipolar curve
  EXPECT_LT(quantile(dh, 0.5), 0.05);
  EXPECT_LT(quantile(dh, 0.99), 0.2);

  // The cloud has the same points, in the scene's UTM zone.
  const io::PlyCloud cloud = io::read_ply(out("cloud.ply"));
  EXPECT_EQ(cloud.epsg, epsg_);
  EXPECT_EQ(cloud.size(), dh.size());
  EXPECT_EQ(cloud.rgb.size(), 3 * cloud.size());
  std::vector<double> dxy;
  std::size_t i = 0;
  for (int v = 0; v < height.height(); ++v)
    for (int u = 0; u < height.width(); ++u)
      if (std::isfinite(height(u, v))) {
        if (std::isfinite((*truth_)(u, v, 0)))
          dxy.push_back(std::hypot(cloud.xyz[3 * i] - (*truth_)(u, v, 0),
                                   cloud.xyz[3 * i + 1] - (*truth_)(u, v, 1)));
        ++i;
      }
  EXPECT_LT(quantile(dxy, 0.5), 0.05);

  const nlohmann::json doc = io::read_sidecar(out("height.json"), "heights");
  EXPECT_EQ(doc["crs"], "EPSG:" + std::to_string(epsg_));
  EXPECT_EQ(doc["counts"]["points"].get<std::size_t>(), dh.size());
  EXPECT_LT(doc["epipolar_error_px"]["median"].get<double>(), 0.05);
  const nlohmann::json cloud_doc = io::read_sidecar(out("cloud.json"), "pointcloud");
  EXPECT_EQ(cloud_doc["cloud"], "cloud.ply");
  EXPECT_EQ(cloud_doc["count"].get<std::size_t>(), cloud.size());
}

// The default lattice solver against the exact per-pixel one: the same points, the same heights
// to well below a millimetre (float32 keeps ~4e-6 m at these heights).
TEST_F(Triangulate, LatticeAgreesWithExactSolver) {
  ASSERT_EQ(
      run_tool("triangulate", shell_quoted(*disparity_) + " -o " +
                                  shell_quoted(out("lattice/height.tif")) + " --quiet --no-cloud")
          .exit_code,
      0);
  ASSERT_EQ(run_tool("triangulate", shell_quoted(*disparity_) + " -o " +
                                        shell_quoted(out("exact/height.tif")) +
                                        " --quiet --no-cloud --exact")
                .exit_code,
            0);
  const ImageF a = io::read_raster(out("lattice/height.tif"));
  const ImageF b = io::read_raster(out("exact/height.tif"));
  const ImageF ea = io::read_raster(out("lattice/height.epipolar.tif"));
  const ImageF eb = io::read_raster(out("exact/height.epipolar.tif"));
  std::size_t both = 0, one = 0;
  double worst = 0, worst_error = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool fa = std::isfinite(a.data()[i]), fb = std::isfinite(b.data()[i]);
    if (fa != fb) ++one;
    if (!fa || !fb) continue;
    ++both;
    worst = std::max(worst, double(std::abs(a.data()[i] - b.data()[i])));
    worst_error = std::max(worst_error, double(std::abs(ea.data()[i] - eb.data()[i])));
  }
  ASSERT_GT(both, 20000u);
  EXPECT_EQ(one, 0u);
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_error, 1e-3);
  const nlohmann::json doc = io::read_sidecar(out("lattice/height.json"), "heights");
  EXPECT_LT(doc["counts"]["solved_exactly"].get<double>(), 0.01 * both);
}

TEST_F(Triangulate, BorderTrimAndLeftGrid) {
  const CommandResult run = run_tool(
      "triangulate", shell_quoted(*disparity_) + " -o " + shell_quoted(out("trim/height.tif")) +
                         " --quiet --no-cloud --border-trim 32 --left-grid " +
                         shell_quoted(out("trim/left.tif")));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const ImageF height = io::read_raster(out("trim/height.tif"));
  for (int v = 0; v < height.height(); ++v)
    for (int u = 0; u < height.width(); ++u)
      if (u < 32 || v < 32 || u >= height.width() - 32 || v >= height.height() - 32) {
        ASSERT_TRUE(std::isnan(height(u, v))) << u << " " << v;
      }
  EXPECT_FALSE(fs::exists(out("trim/cloud.ply")));
  // On the left grid the heights are the left view's own xyz heights.
  const nlohmann::json doc = io::read_sidecar(out("trim/height.json"), "heights");
  const int x0 = doc["left_grid"]["origin"][0], y0 = doc["left_grid"]["origin"][1];
  const ImageF left = io::read_raster(out("trim/left.tif"));
  const Image<double> xyz = io::read_raster_as<double>(scratch_->path() / "left.xyz.tif");
  std::vector<double> dh;
  for (int j = 1; j + 1 < left.height(); ++j)
    for (int i = 1; i + 1 < left.width(); ++i) {
      const int x = x0 + i, y = y0 + j;
      if (!std::isfinite(left(i, j)) || x + 1 >= xyz.width() || y + 1 >= xyz.height()) continue;
      double lo = INFINITY, hi = -INFINITY;  // flat surroundings only: no edges
      for (int k = -1; k <= 1; ++k)
        for (int l = -1; l <= 1; ++l) {
          lo = std::min(lo, xyz(x + k, y + l, 2));
          hi = std::max(hi, xyz(x + k, y + l, 2));
        }
      if (hi - lo < 0.05) dh.push_back(std::abs(left(i, j) - xyz(x, y, 2)));
    }
  ASSERT_GT(dh.size(), 10000u);
  EXPECT_LT(quantile(dh, 0.5), 0.05);
}

TEST_F(Triangulate, OtherCrsOnRequest) {
  const CommandResult run = run_tool("triangulate", shell_quoted(*disparity_) + " -o " +
                                                        shell_quoted(out("geo/height.tif")) +
                                                        " --quiet --t-srs EPSG:4326");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const io::PlyCloud cloud = io::read_ply(out("geo/cloud.ply"));
  EXPECT_EQ(cloud.epsg, 4326);
  EXPECT_NEAR(cloud.xyz[0], -81.66, 0.5);  // Jacksonville, the default scene
  EXPECT_NEAR(cloud.xyz[1], 30.3, 0.5);
}

TEST_F(Triangulate, BadInputIsRefused) {
  const fs::path dir = scratch_->path() / "bad";
  fs::create_directories(dir);
  // A disparity of the wrong size for its rect.json.
  io::write_raster(dir / "small.tif", ImageF(10, 10, 1, 50.f));
  io::write_sidecar(dir / "small.json",
                    io::make_sidecar("disparity", {"test", "0", "test", ""},
                                     {{"rectification", "../rect/rect.json"}}, {}));
  CommandResult run = run_tool(
      "triangulate", shell_quoted(dir / "small.json") + " -o " + shell_quoted(dir / "h.tif"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("but its rect.json says"), std::string::npos) << run.err;
  // An all-NaN disparity: an error, and no output that looks like a result.
  const rectify::Rectification r =
      rectify::read_rectification(scratch_->path() / "rect" / "rect.json").rectification;
  io::write_raster(dir / "nan.tif", ImageF(r.width, r.height, 1, NAN));
  io::write_sidecar(dir / "nan.json",
                    io::make_sidecar("disparity", {"test", "0", "test", ""},
                                     {{"rectification", "../rect/rect.json"}}, {}));
  run =
      run_tool("triangulate", shell_quoted(dir / "nan.tif") + " -o " + shell_quoted(dir / "h.tif"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_NE(run.err.find("no valid disparity"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir / "h.tif"));
  EXPECT_FALSE(fs::exists(dir / "h.json"));
  // Unknown EPSG, and a CRS that is not an EPSG code.
  run = run_tool("triangulate", shell_quoted(*disparity_) + " -o " + shell_quoted(dir / "h.tif") +
                                    " --t-srs EPSG:999999");
  EXPECT_EQ(run.exit_code, 3) << run.err;
  run = run_tool("triangulate",
                 shell_quoted(*disparity_) + " -o " + shell_quoted(dir / "h.tif") + " --t-srs utm");
  EXPECT_EQ(run.exit_code, 2) << run.err;
  // A disparity without sidecar and no --rect.
  run = run_tool("triangulate",
                 shell_quoted(dir / "orphan.tif") + " -o " + shell_quoted(dir / "h.tif"));
  EXPECT_EQ(run.exit_code, 2) << run.err;  // CLI11: the file does not exist
}

}  // namespace
}  // namespace diastereo::test
