// eval-mae, eval-table and eval-disparity run as a user runs them: a synthetic GT (DFC layout)
// against shifted, offset and broken predictions, the reports aggregated into the paper's
// table, and the exit codes.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class EvalTools : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new ScratchDir;
    synth::DatasetSpec spec = synth::preset_spec("synchronic");
    spec.scene.size_m = 128;  // 256 × 256 cells at 0.5 m
    for (synth::ViewSpec& v : spec.views) v.width = v.height = 64, v.supersampling = 1;
    synth::write_dataset(spec, {scratch_->path(), false, false, "dfc", "JAX_901", {}},
                         {"test", "0", "test", "x"}, Execution{});
  }
  static void TearDownTestSuite() { delete scratch_; }
  static fs::path dir() { return scratch_->path(); }
  static fs::path gt() { return dir() / "JAX_901_DSM.tif"; }

  // The GT moved by (dx, dy) cells and raised by dz, on the GT grid.
  static fs::path prediction(const std::string& name, int dx, int dy, float dz,
                             bool all_nan = false) {
    const ImageF g = io::read_raster(gt());
    ImageF p(g.width(), g.height(), 1, NAN);
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        const int sx = x - dx, sy = y - dy;
        if (!all_nan && sx >= 0 && sy >= 0 && sx < g.width() && sy < g.height())
          p(x, y) = g(sx, sy) + dz;
      }
    const io::RasterInfo info = io::raster_info(gt());
    io::WriteOptions o;
    o.geotransform = info.geotransform, o.crs = "EPSG:32617";
    const fs::path path = dir() / (name + ".tif");
    io::write_raster(path, p, o);
    return path;
  }

  static CommandResult eval(const fs::path& pred, const std::string& report,
                            const std::string& extra = "") {
    return run_tool("eval-mae", "--pred " + shell_quoted(pred) + " --gt " + shell_quoted(gt()) +
                                    " -o " + shell_quoted(dir() / "reports" / report) +
                                    " --quiet " + extra);
  }
  static json report(const std::string& name) {
    return json::parse(read_text(dir() / "reports" / name));
  }

  static ScratchDir* scratch_;
};
ScratchDir* EvalTools::scratch_ = nullptr;

TEST_F(EvalTools, RecoversShiftAndOffsetAndDrawsTheErrors) {
  const CommandResult run =
      eval(prediction("shifted", 6, -3, 1.75f), "a.json",
           "--method sgm --split diachronic --pair p1 --error-map " +
               shell_quoted(dir() / "err.tif") + " --quicklook " + shell_quoted(dir() / "err.png"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json r = report("a.json");
  EXPECT_EQ(r["labels"]["aoi"], "JAX_901");
  EXPECT_EQ(r["labels"]["dataset"], "DFC2019");
  EXPECT_EQ(r["labels"]["method"], "sgm");
  for (const char* v : {"raw", "no_trees_water", "no_water"}) {
    const json& d = r["variants"][v];
    EXPECT_EQ(d["registration"]["dx"], 6) << v;
    EXPECT_EQ(d["registration"]["dy"], -3) << v;
    EXPECT_NEAR(d["registration"]["dz"].get<double>(), -1.75, 1e-4) << v;
    EXPECT_LT(d["mae"].get<double>(), 1e-4) << v;
    EXPECT_NEAR(d["completeness"].get<double>(), d["covalid_fraction_of_gt"].get<double>(), 1e-12);
  }
  EXPECT_TRUE(fs::exists(dir() / "err.tif"));
  const io::RasterInfo png = io::raster_info(dir() / "err.png");
  EXPECT_EQ(png.band_count(), 3);
  EXPECT_GT(png.height, 256);  // the legend strip under the map
}

TEST_F(EvalTools, ShiftBeyondTheSearchRangeIsFlagged) {
  const CommandResult run = eval(prediction("far", 60, 0, 0), "far.json", "--split diachronic");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("beyond the search range"), std::string::npos) << run.err;
  EXPECT_TRUE(
      report("far.json")["variants"]["raw"]["registration"]["beyond_search_range"].get<bool>());
}

TEST_F(EvalTools, UndefinedMaeIsAStatusNotAZero) {
  const CommandResult run =
      eval(prediction("nan", 0, 0, 0, true), "nan.json", "--split diachronic");
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_NE(run.err.find("no_valid_pixels"), std::string::npos) << run.err;
  const json r = report("nan.json");
  EXPECT_EQ(r["status"], "no_valid_pixels");
  EXPECT_TRUE(r["mae"]["raw"].is_null());
  EXPECT_EQ(run_tool("eval-mae", "--gt " + shell_quoted(gt()) + " -o x.json").exit_code, 2);
}

// Two reports of their own folder through the paper's table.
TEST_F(EvalTools, TableOfTheReports) {
  ASSERT_EQ(eval(prediction("b", 2, 2, 0.5f), "table/b.json", "--method sgm --split synchronic")
                .exit_code,
            0);
  ASSERT_EQ(
      eval(prediction("c", 0, 0, 0), "table/c.json", "--method sgm --split synchronic --no-align")
          .exit_code,
      0);
  const CommandResult run = run_tool("eval-table", shell_quoted(dir() / "reports" / "table") +
                                                       " --csv " + shell_quoted(dir() / "t.csv"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("| method |"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("### MAE (m), no_trees_water (mae_filtered)"), std::string::npos);
  EXPECT_NE(run.out.find("| sgm | 0.00 ± 0.00 |"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("excluded"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir() / "t.csv"));
  write_text(dir() / "not_a_report.json", "{}");
  EXPECT_EQ(run_tool("eval-table", shell_quoted(dir() / "not_a_report.json")).exit_code, 3);
}

TEST_F(EvalTools, DisparityMetrics) {
  ImageF gt_d(32, 16, 1, 40.0f), pred(32, 16, 1, 40.5f);
  gt_d(0, 0) = NAN;
  io::write_raster(dir() / "gt_d.tif", gt_d);
  io::write_raster(dir() / "pred_d.tif", pred);
  const CommandResult run =
      run_tool("eval-disparity", "--pred " + shell_quoted(dir() / "pred_d.tif") + " --gt " +
                                     shell_quoted(dir() / "gt_d.tif") + " -o " +
                                     shell_quoted(dir() / "dm.json") + " --pairs-csv " +
                                     shell_quoted(dir() / "dm.csv"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json m = json::parse(read_text(dir() / "dm.json"));
  EXPECT_DOUBLE_EQ(m["global"]["epe"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(m["global"]["good1"].get<double>(), 1.0);
  EXPECT_EQ(m["global"]["valid_gt_pixels"], 32 * 16 - 1);
  EXPECT_EQ(read_text(dir() / "dm.csv").substr(0, 31), "file,epe,rmse,good1,good3,good5");
  EXPECT_EQ(
      run_tool("eval-disparity", "--pred " + shell_quoted(dir() / "pred_d.tif") + " -o x.json")
          .exit_code,
      2);
}

}  // namespace
}  // namespace diastereo::test
