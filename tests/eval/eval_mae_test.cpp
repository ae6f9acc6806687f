// eval-mae as a library: the ground truth (nodata, DFC layout, classes), the prediction on the
// GT grid, the three variants, and the statuses of undefined MAEs.

#include "diastereo/eval/eval_mae.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/eval/resample.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "eval/dsm_fixture.hpp"
#include "support/test_support.hpp"

namespace diastereo::eval {
namespace {

namespace fs = std::filesystem;
using diastereo::test::ScratchDir;
using nlohmann::json;

void write_on_grid(const fs::path& path, const ImageF& img, const Grid& g) {
  io::WriteOptions o;
  o.geotransform = g.geotransform, o.crs = g.crs;
  io::write_raster(path, img, o);
}

// Classes: trees in one block, water in another, the rest building/ground.
Image<std::uint8_t> classes(int w, int h) {
  Image<std::uint8_t> c(w, h, 1, 2);
  for (int y = 10; y < 40; ++y)
    for (int x = 20; x < 60; ++x) c(x, y) = kClassTrees;
  for (int y = 100; y < 130; ++y)
    for (int x = 150; x < 200; ++x) c(x, y) = kClassWater;
  return c;
}

struct Fixture {
  ScratchDir dir;
  Grid grid = test::utm_grid(256, 240);
  ImageF gt = test::town_dsm(256, 240);
  fs::path gt_path = dir / "gt_dsm.tif", cls_path = dir / "gt_cls.tif";
  Fixture() {
    write_on_grid(gt_path, gt, grid);
    io::WriteOptions o;
    o.geotransform = grid.geotransform, o.crs = grid.crs;
    io::write_raster(cls_path, classes(256, 240), o);
  }
  json run(const ImageF& pred, EvalMaeJob job = {}) {
    write_on_grid(dir / "dsm.tif", pred, grid);
    job.prediction = dir / "dsm.tif", job.ground_truth = gt_path, job.output = dir / "report.json";
    return run_eval_mae(job, {"eval-mae", "0", "test", ""});
  }
};

TEST(EvalMae, ShiftedAndOffsetPredictionScoresZeroAfterRegistration) {
  Fixture f;
  const json doc = f.run(test::shifted(f.gt, 7, -4, 2.5f));
  EXPECT_EQ(doc["schema"], "diastereo.evaluation");
  EXPECT_EQ(doc["status"], "ok");
  for (const char* v : {"raw", "no_trees_water", "no_water"}) {
    const json& d = doc["variants"][v];
    EXPECT_EQ(d["status"], "ok") << v;
    EXPECT_EQ(d["registration"]["dx"], 7) << v;
    EXPECT_EQ(d["registration"]["dy"], -4) << v;
    EXPECT_NEAR(d["registration"]["dz"].get<double>(), -2.5, 1e-5) << v;
    EXPECT_LT(d["mae"].get<double>(), 1e-5) << v;
  }
  // Without alignment the same prediction is metres off.
  EvalMaeJob raw;
  raw.align = false;
  const json unaligned = f.run(test::shifted(f.gt, 7, -4, 2.5f), raw);
  EXPECT_GT(unaligned["variants"]["raw"]["mae"].get<double>(), 2.0);
  EXPECT_TRUE(unaligned["variants"]["raw"]["registration"].is_null());
}

TEST(EvalMae, MasksRemoveExactlyTheTreeAndWaterCells) {
  Fixture f;
  const json doc = f.run(f.gt);
  const long cells = 256 * 240, trees = 30 * 40, water = 30 * 50;
  EXPECT_EQ(doc["variants"]["raw"]["masked_cells"], 0);
  EXPECT_EQ(doc["variants"]["no_trees_water"]["masked_cells"], trees + water);
  EXPECT_EQ(doc["variants"]["no_water"]["masked_cells"], water);
  EXPECT_EQ(doc["variants"]["no_trees_water"]["cells"]["gt_valid"], cells - trees - water);
  EXPECT_EQ(doc["variants"]["no_water"]["cells"]["gt_valid"], cells - water);
  EXPECT_EQ(doc["variants"]["raw"]["mae"], 0.0);
  EXPECT_EQ(doc["variants"]["raw"]["paper_column"], "mae");
  EXPECT_EQ(doc["variants"]["no_trees_water"]["paper_column"], "mae_filtered");
  // An error only on the trees: the raw MAE sees it, the filtered one does not.
  ImageF pred = f.gt;
  for (int y = 10; y < 40; ++y)
    for (int x = 20; x < 60; ++x) pred(x, y) += 10;
  const json with_tree_error = f.run(pred);
  EXPECT_GT(with_tree_error["variants"]["raw"]["mae"].get<double>(), 0.1);
  EXPECT_LT(with_tree_error["variants"]["no_trees_water"]["mae"].get<double>(), 1e-6);
  EXPECT_GT(with_tree_error["variants"]["no_water"]["mae"].get<double>(), 0.1);
}

TEST(EvalMae, GtSentinelsAndDeclaredNodataAreMaskedAndCounted) {
  Fixture f;
  ImageF gt = f.gt;
  gt(0, 0) = -999, gt(1, 0) = -999, gt(2, 0) = NAN;
  write_on_grid(f.gt_path, gt, f.grid);
  const json doc = f.run(f.gt);
  EXPECT_EQ(doc["gt_nodata"]["sentinel"], 2);
  EXPECT_EQ(doc["gt_nodata"]["nan"], 1);
  EXPECT_EQ(doc["variants"]["raw"]["cells"]["gt_valid"], 256 * 240 - 3);
  EXPECT_EQ(doc["variants"]["raw"]["mae"], 0.0);  // −999 would give an enormous MAE
}

TEST(EvalMae, AllNanPredictionHasAnUndefinedMaeNotZero) {
  Fixture f;
  const json doc = f.run(ImageF(256, 240, 1, NAN));
  EXPECT_EQ(doc["status"], "no_valid_pixels");
  EXPECT_TRUE(doc["variants"]["raw"]["mae"].is_null());
  EXPECT_TRUE(doc["mae"]["raw"].is_null());
  // And it is on disk that way (JSON null), readable as a sidecar.
  const json back = io::read_sidecar(f.dir / "report.json", "evaluation");
  EXPECT_TRUE(back["variants"]["no_water"]["mae"].is_null());
}

TEST(EvalMae, NoOverlapIsItsOwnStatus) {
  Fixture f;
  Grid far = f.grid;
  far.geotransform[0] += 10000;
  write_on_grid(f.dir / "far.tif", f.gt, far);
  EvalMaeJob job;
  job.prediction = f.dir / "far.tif", job.ground_truth = f.gt_path, job.output = f.dir / "r.json";
  const json doc = run_eval_mae(job, {"eval-mae", "0", "test", ""});
  EXPECT_EQ(doc["status"], "no_overlap");
  EXPECT_EQ(doc["prediction_resampling"]["overlap_cells"], 0);
  EXPECT_TRUE(doc["variants"]["raw"]["mae"].is_null());
}

TEST(EvalMae, PredictionOnAnotherGridIsResampledOntoTheGt) {
  Fixture f;
  // The same surface on a grid 20 cells larger each side, shifted by whole cells: nearest
  // neighbour at the GT cell centres gives back the GT exactly.
  Grid big = test::utm_grid(296, 280);
  big.geotransform[0] -= 20 * 0.5, big.geotransform[3] += 20 * 0.5;
  ImageF pred(296, 280, 1, NAN);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 256; ++x) pred(x + 20, y + 20) = f.gt(x, y);
  const Resampled r = resample_to_grid(pred, big, f.grid);
  EXPECT_EQ(r.method, "nearest");
  for (int y = 0; y < 240; y += 7)
    for (int x = 0; x < 256; x += 5) ASSERT_EQ(r.values(x, y), f.gt(x, y));
  // The same grid given by WKT instead of EPSG is still the identity.
  EXPECT_EQ(resample_to_grid(f.gt, f.grid, f.grid).method, "identity");
}

TEST(EvalMae, ClassesOfAnotherSizeAreResizedNearest) {
  Fixture f;
  // CLS at half resolution: nearest upsampling doubles every class cell.
  Image<std::uint8_t> half(128, 120, 1, 2);
  for (int y = 5; y < 20; ++y)
    for (int x = 10; x < 30; ++x) half(x, y) = kClassTrees;
  io::write_raster(f.cls_path, half);
  const json doc = f.run(f.gt);
  EXPECT_TRUE(doc["classes"]["resized_nearest"].get<bool>());
  EXPECT_EQ(doc["classes"]["file_size"], json({128, 120}));
  EXPECT_EQ(doc["variants"]["no_trees_water"]["masked_cells"], 4 * 15 * 20);
}

TEST(EvalMae, DfcLayoutWithoutGeoreferencingUsesTheTxtAndTheCityEpsg) {
  ScratchDir dir;
  const ImageF gt = test::town_dsm(128, 128);
  io::write_raster(dir / "OMA_247_DSM.tif", gt);  // no geotransform, no CRS
  diastereo::test::write_text(dir / "OMA_247_DSM.txt", "435000.0\n3350000.0\n128\n0.5\n");
  GroundTruthOptions o;
  const GroundTruth g = read_ground_truth(dir / "OMA_247_DSM.tif", o);
  EXPECT_EQ(g.grid.epsg, 32615);
  EXPECT_DOUBLE_EQ(g.grid.geotransform[0], 435000.0);
  EXPECT_DOUBLE_EQ(g.grid.geotransform[3], 3350000.0 + 64.0);  // upper-left = yoff + size·res
  EXPECT_DOUBLE_EQ(g.grid.geotransform[5], -0.5);
  EXPECT_FALSE(g.classes.has_value());
  diastereo::test::write_text(dir / "OMA_247_DSM.txt", "435000.0\n3350000.0\n64\n0.5\n");
  EXPECT_EQ(
      diastereo::test::error_from([&] { read_ground_truth(dir / "OMA_247_DSM.tif", o); }).kind(),
      ErrorKind::Input);
  EXPECT_EQ(dfc_aoi("OMA_247_DSM.tif"), "OMA_247");
  EXPECT_EQ(dfc_city_epsg("JAX_004_CLS.tif"), 32617);
}

// synth-scene --layout dfc: <AOI>_DSM.tif (georeferenced), <AOI>_DSM.txt and <AOI>_CLS.tif.
TEST(EvalMae, SynthDfcLayoutReadsBackOnTheRightGrid) {
  ScratchDir dir;
  synth::DatasetSpec spec = synth::preset_spec("synchronic");
  spec.scene.size_m = 64;
  for (synth::ViewSpec& v : spec.views) v.width = v.height = 64, v.supersampling = 1;
  const json scene = synth::write_dataset(spec, {dir.path(), false, false, "dfc", "JAX_901", {}},
                                          {"test", "0", "test", "x"}, Execution{});
  const GroundTruth from_tiff = read_ground_truth(dir / "JAX_901_DSM.tif", {});
  const Grid from_txt = grid_from_dfc_txt(dir / "JAX_901_DSM.txt", 32617);
  EXPECT_TRUE(from_tiff.grid.same_as(from_txt))
      << from_tiff.grid.geotransform[3] << " vs " << from_txt.geotransform[3];
  EXPECT_TRUE(from_tiff.classes.has_value());  // <AOI>_CLS.tif found beside the DSM
  EvalMaeJob job;
  job.prediction = dir / "JAX_901_DSM.tif", job.ground_truth = dir / "JAX_901_DSM.tif";
  const EvalLabels l = default_labels(job);
  EXPECT_EQ(l.aoi, "JAX_901");
  EXPECT_EQ(l.dataset, "DFC2019");
}

}  // namespace
}  // namespace diastereo::eval
