// LAS output read back by an independent reader (copc.js, tests/las/compare_las_ply.js): the
// real Pléiades tile of s2p's triangulation fixture through `triangulate --format las` and
// `--format ply`, and `diastereo run` with point_cloud.format las against the same run in PLY.
// The reader must find the PLY's points to the millimetre, its colours, CRS and epipolar errors,
// and the pair index; our own DSM rasterization must read the LAS clouds too. The reader is
// installed by tests/las/install_reader.sh (npm); without node, npm or the registry the
// comparisons are skipped, saying so.

#include "diastereo/io/las.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/s2p_fixture.hpp"
#include "support/small_synthetic_pair.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kSkipped = 77;

fs::path source_dir() {
  return DIASTEREO_SOURCE_DIR;
}

// build/tests/las_reader: where the reader is installed (once per build folder).
fs::path reader_dir() {
  return fs::path(DIASTEREO_BIN_DIR).parent_path() / "tests" / "las_reader";
}

// Installs the reader if needed; "" when it is there, else why not.
std::string install_reader() {
  static const CommandResult install =
      run_command("bash " + shell_quoted(source_dir() / "tests/las/install_reader.sh") + " " +
                  shell_quoted(reader_dir()));
  if (install.exit_code == 0) return "";
  return "the independent LAS reader (npm copc) is unavailable: " + install.err;
}

// compare_las_ply.js on the pair; its exit code (77: no reader) and what it said.
CommandResult compare_with_reader(const fs::path& las, const fs::path& ply, int pair_index,
                                  const fs::path& intensity_out = {}) {
  return run_command("NODE_PATH=" + shell_quoted(reader_dir() / "node_modules") + " node " +
                     shell_quoted(source_dir() / "tests/las/compare_las_ply.js") + " " +
                     shell_quoted(las) + " " + shell_quoted(ply) + " " +
                     std::to_string(pair_index) +
                     (intensity_out.empty() ? "" : " " + shell_quoted(intensity_out)));
}

#define DIASTEREO_REQUIRE_LAS_READER() \
  if (const std::string why = install_reader(); !why.empty()) GTEST_SKIP() << why

class LasOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    left_ = data_file("pleiades_pair/img_01.tif");
    right_ = data_file("pleiades_pair/img_02.tif");
    pair_dir_ = data_file("s2p_triangulation/pair_1");
    if (left_.empty() || right_.empty() || pair_dir_.empty())
      GTEST_SKIP() << missing_data_message("pleiades_pair/ and s2p_triangulation/pair_1/");
    write_fixture(scratch_.path(), pair_dir_, left_, right_);
  }
  CommandResult triangulate(const std::string& args) {
    return run_tool("triangulate", shell_quoted(scratch_ / "disp.json") +
                                       " --keep-all --left-roi 500 150 350 350 --quiet " + args);
  }

  ScratchDir scratch_;
  fs::path left_, right_, pair_dir_;
};

TEST_F(LasOutput, TriangulateLasIsThePlyOfTheSameRunForAnIndependentReader) {
  CommandResult run = triangulate("-o " + shell_quoted(scratch_ / "ply/height.tif"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = triangulate("-o " + shell_quoted(scratch_ / "las/height.tif") +
                    " --format las --pair-index 3");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const fs::path las = scratch_ / "las/cloud.las", ply = scratch_ / "ply/cloud.ply";
  ASSERT_TRUE(fs::exists(las));
  EXPECT_FALSE(fs::exists(scratch_ / "las/cloud.ply"));
  const json sidecar = io::read_sidecar(scratch_ / "las/cloud.json", "pointcloud");
  EXPECT_EQ(sidecar["format"], "las");
  EXPECT_EQ(sidecar["cloud"], "cloud.las");
  EXPECT_EQ(sidecar["params"]["format"], "las");
  EXPECT_GT(sidecar["count"].get<std::size_t>(), 100000u);  // 350² pixels, most with a point

  DIASTEREO_REQUIRE_LAS_READER();
  const fs::path intensity = scratch_ / "intensity.u16";
  const CommandResult read = compare_with_reader(las, ply, 3, intensity);
  if (read.exit_code == kSkipped) GTEST_SKIP() << read.err;
  ASSERT_EQ(read.exit_code, 0) << read.out << read.err;
  std::cout << "copc.js: " << read.out;
  // The comparison can fail: the same files with another pair index do not match.
  EXPECT_EQ(compare_with_reader(las, ply, 2).exit_code, 1);

  // Intensity: the rectified left pixel's own panchromatic value (12-bit Pléiades), in the
  // order of the points (row by row over the finite heights).
  const ImageF heights = io::read_raster(scratch_ / "las/height.tif");
  const ImageF grey = io::read_raster(pair_dir_ / "rectified_ref.tif");
  std::ifstream in(intensity, std::ios::binary);
  std::vector<std::uint16_t> values(sidecar["count"].get<std::size_t>());
  in.read(reinterpret_cast<char*>(values.data()), std::streamsize(2 * values.size()));
  ASSERT_TRUE(in);
  std::size_t i = 0, mismatches = 0, above_255 = 0;
  for (int v = 0; v < heights.height(); ++v)
    for (int u = 0; u < heights.width(); ++u) {
      if (!std::isfinite(heights(u, v))) continue;
      const double expected = std::clamp(std::round(double(grey(u, v))), 0.0, 65535.0);
      mismatches += values[i] != expected;
      above_255 += values[i] > 255;
      ++i;
    }
  EXPECT_EQ(i, values.size());
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GT(above_255, values.size() / 10);  // the raw values (105 to 717), not the 8-bit stretch
}

TEST_F(LasOutput, RasterizeDsmReadsTheLasCloudAsThePly) {
  ASSERT_EQ(triangulate("-o " + shell_quoted(scratch_ / "ply/height.tif")).exit_code, 0);
  ASSERT_EQ(
      triangulate("-o " + shell_quoted(scratch_ / "las/height.tif") + " --format las").exit_code,
      0);
  for (const char* kind : {"ply", "las"}) {
    const CommandResult r =
        run_tool("rasterize-dsm", shell_quoted(scratch_ / kind / "cloud.json") + " -o " +
                                      shell_quoted(scratch_ / kind / "dsm.tif") +
                                      " --resolution 0.5 --aggregation mean --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const ImageF a = io::read_raster(scratch_ / "ply/dsm.tif");
  const ImageF b = io::read_raster(scratch_ / "las/dsm.tif");
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  std::size_t cells = 0, close = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!std::isfinite(a.data()[k])) continue;
    ++cells;
    close += std::abs(a.data()[k] - b.data()[k]) <= 0.001;  // a point may move 0.5 mm
  }
  EXPECT_GT(cells, 50000u);
  // A point within 0.5 mm of a cell edge may change cells (~0.2 % of the points per axis at
  // 0.5 m cells), and with it the mean of two cells; every other cell is the same to 1 mm.
  EXPECT_GT(close, 0.99 * cells);
  const json sidecar = io::read_sidecar(scratch_ / "las/dsm.json", "dsm");
  EXPECT_EQ(sidecar["sources"][0]["epsg"], 32740);
}

TEST_F(LasOutput, UnwritableCloudAndUnknownFormatAreRefused) {
  CommandResult run = triangulate("-o " + shell_quoted(scratch_ / "out/height.tif") +
                                  " --format las --cloud /nonexistent-dir/x.las");
  EXPECT_EQ(run.exit_code, kExitUsage) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_EQ(run.err.rfind("error: ", 0), 0u) << run.err;
  EXPECT_NE(run.err.find("/nonexistent-dir"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(scratch_ / "out")) << "nothing written, not even the heights";

  run = triangulate("-o " + shell_quoted(scratch_ / "out/height.tif") + " --format xyz");
  EXPECT_EQ(run.exit_code, kExitUsage) << run.err;
  EXPECT_NE(run.err.find("ply or las"), std::string::npos) << run.err;
  run = triangulate("-o " + shell_quoted(scratch_ / "out/height.tif") + " --format ply --cloud " +
                    shell_quoted(scratch_ / "x.las"));
  EXPECT_EQ(run.exit_code, kExitUsage) << run.err;
  EXPECT_NE(run.err.find("--format"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(scratch_ / "out"));
}

// diastereo run over the small synthetic pair, once with PLY clouds and once with LAS: the
// unit's cloud.las is the cloud.ply of the other run, and the merged DSMs agree to 1 mm.
class PipelineLas : public OnSmallPair<PipelineLas> {
 protected:
  static fs::path config(const std::string& name, const json& extra) {
    json doc = {{"images", {"left.tif", "right.tif"}},
                {"altitude_range", {-40, 60}},
                {"tiles", {{"size", 256}}},
                {"output", name}};
    doc.update(extra);
    const fs::path path = scratch_->path() / (name + ".json");
    write_text(path, doc.dump(2));
    return path;
  }
};

TEST_F(PipelineLas, RunWithLasCloudsMergesTheSameDsm) {
  for (const auto& [name, format] : {std::pair{"ply", "ply"}, std::pair{"las", "las"}}) {
    const CommandResult run = run_tool(
        "diastereo",
        "run " + shell_quoted(config(name, {{"point_cloud", {{"format", format}}}})) + " --quiet");
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  const fs::path unit = "pairs/00_01/tile_y000000_x000000";
  const fs::path las_unit = scratch_->path() / "las" / unit;
  const fs::path ply_unit = scratch_->path() / "ply" / unit;
  ASSERT_TRUE(fs::exists(las_unit / "cloud.las")) << las_unit;
  EXPECT_FALSE(fs::exists(las_unit / "cloud.ply"));
  EXPECT_EQ(io::read_sidecar(las_unit / "cloud.json", "pointcloud")["format"], "las");
  const json resolved = json::parse(read_text(scratch_->path() / "las" / "config.resolved.json"));
  EXPECT_EQ(resolved["point_cloud"]["format"], "las");

  const ImageF a = io::read_raster(scratch_->path() / "ply" / "dsm.tif");
  const ImageF b = io::read_raster(scratch_->path() / "las" / "dsm.tif");
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  std::size_t cells = 0, close = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!std::isfinite(a.data()[k])) continue;
    ++cells;
    close += std::abs(a.data()[k] - b.data()[k]) <= 0.001;
  }
  EXPECT_GT(cells, 1000u);
  EXPECT_GT(close, 0.99 * cells);  // as above: points on a cell edge may change cells

  DIASTEREO_REQUIRE_LAS_READER();
  const CommandResult read = compare_with_reader(las_unit / "cloud.las", ply_unit / "cloud.ply", 0);
  if (read.exit_code == kSkipped) GTEST_SKIP() << read.err;
  EXPECT_EQ(read.exit_code, 0) << read.out << read.err;
}

}  // namespace
}  // namespace diastereo::test
