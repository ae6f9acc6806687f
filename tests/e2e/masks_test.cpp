// Masks end to end (docs/masks.md): a synthetic pair with a cloud and its shadow drawn into one
// view (synth-scene --clouds), run without and with the cloud mask synth-scene writes, the
// cloud once in the reference image and once in the other (the odd image first and last).

#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The cells of `grid_file`'s grid whose centre lies in a polygon of `vector_file`, by GDAL's own
// rasterizer (not diastereo's), for an independent footprint.
ImageU8 footprint(const fs::path& vector_file, const fs::path& grid_file) {
  GDALAllRegister();
  const io::RasterInfo info = io::raster_info(grid_file);
  GDALDatasetUniquePtr grid(GetGDALDriverManager()->GetDriverByName("MEM")->Create(
      "", info.width, info.height, 1, GDT_Byte, nullptr));
  std::array<double, 6> t = *info.geotransform;
  grid->SetGeoTransform(t.data());
  grid->SetProjection(info.crs_wkt.c_str());
  GDALDatasetUniquePtr vector(GDALDataset::Open(vector_file.c_str(), GDAL_OF_VECTOR));
  EXPECT_TRUE(vector) << vector_file;
  OGRLayerH layer = OGRLayer::ToHandle(vector->GetLayer(0));
  int band = 1;
  double burn = 1;
  EXPECT_EQ(GDALRasterizeLayers(grid.get(), 1, &band, 1, &layer, nullptr, nullptr, &burn, nullptr,
                                nullptr, nullptr),
            CE_None);
  ImageU8 out(info.width, info.height);
  EXPECT_EQ(grid->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, info.width, info.height, out.data(),
                                             info.width, info.height, GDT_Byte, 0, 0),
            CE_None);
  return out;
}

// `m` shrunk (grow < 0) or grown by |grow| cells (a square, enough for margins).
ImageU8 morph(const ImageU8& m, int grow) {
  ImageU8 out(m.width(), m.height());
  const int r = std::abs(grow);
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x) {
      bool any = false, all = true;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = std::clamp(x + dx, 0, m.width() - 1);
          const int yy = std::clamp(y + dy, 0, m.height() - 1);
          any = any || m(xx, yy);
          all = all && m(xx, yy);
        }
      out(x, y) = grow > 0 ? any : all;
    }
  return out;
}

struct Area {
  long cells = 0, valid = 0, off_2m = 0;
  double abs_error = 0;
  double valid_share() const { return cells ? double(valid) / cells : 0; }
  double mae() const { return valid ? abs_error / valid : NAN; }
};

Area area(const ImageF& dsm, const ImageF& gt, const ImageU8& where) {
  Area a;
  for (int y = 0; y < dsm.height(); ++y)
    for (int x = 0; x < dsm.width(); ++x) {
      if (!where(x, y) || !std::isfinite(gt(x, y))) continue;
      ++a.cells;
      if (!std::isfinite(dsm(x, y))) continue;
      ++a.valid;
      const double e = std::abs(dsm(x, y) - gt(x, y));
      a.abs_error += e;
      a.off_2m += e > 2;
    }
  return a;
}

// The cloud and shadow outlines of synth-scene's GeoJSON back in the cloudy view's pixels
// (localised at `height` there, so projecting at `height` is the exact inverse).
std::vector<std::vector<Point2>> image_outlines(const json& geojson, const rpc::RpcModel& model,
                                                double height) {
  std::vector<std::vector<Point2>> rings;
  for (const json& f : geojson["features"]) {
    rings.emplace_back();
    for (const json& v : f["geometry"]["coordinates"][0])
      rings.back().push_back(rpc::project(model, {v[0].get<double>(), v[1].get<double>(), height}));
  }
  return rings;
}

bool inside(const std::vector<Point2>& ring, Point2 p) {
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    if ((ring[i].y > p.y) != (ring[j].y > p.y) &&
        p.x < ring[j].x + (p.y - ring[j].y) * (ring[i].x - ring[j].x) / (ring[i].y - ring[j].y))
      in = !in;
  return in;
}

// DSM cells whose point, projected into the cloudy view at its own height, lands under a cloud
// or a shadow there: heights that came from the cloudy pixels.
long cells_seen_under_the_cloud(const fs::path& dsm_path, const fs::path& view,
                                const fs::path& clouds, double ground_height) {
  const rpc::RpcModel model = rpc::image_rpc(view, {});
  const auto rings = image_outlines(json::parse(read_text(clouds)), model, ground_height);
  const ImageF dsm = io::read_raster(dsm_path);
  const io::RasterInfo info = io::raster_info(dsm_path);
  const std::array<double, 6> t = *info.geotransform;
  const io::CrsTransform to_lonlat(info.crs_wkt, "EPSG:4326");
  long count = 0;
  for (int y = 0; y < dsm.height(); ++y)
    for (int x = 0; x < dsm.width(); ++x) {
      if (!std::isfinite(dsm(x, y))) continue;
      double e = t[0] + (x + 0.5) * t[1], n = t[3] + (y + 0.5) * t[5];
      if (!to_lonlat.forward(e, n)) continue;
      const Point2 p = rpc::project(model, {e, n, double(dsm(x, y))});
      count += std::any_of(rings.begin(), rings.end(),
                           [&](const std::vector<Point2>& r) { return inside(r, p); });
    }
  return count;
}

class CloudMask : public ::testing::TestWithParam<int> {};

TEST_P(CloudMask, KeepsTheCloudOutOfTheDsmAndChangesNothingElse) {
  const int cloudy = GetParam();
  ScratchDir dir;
  const CommandResult scene = run_tool(
      "synth-scene", "--preset synchronic --clouds 1 --cloud-view " + std::to_string(cloudy) +
                         " --quiet --out " + shell_quoted(dir.path()));
  ASSERT_EQ(scene.exit_code, 0) << scene.err;
  const std::string view = cloudy == 0 ? "left" : "right";
  const fs::path clouds = dir / (view + ".clouds.geojson");
  ASSERT_TRUE(fs::exists(clouds));
  const json ground = json::parse(read_text(dir / "scene.json"));
  const double ground_height = ground["params"]["scene"]["ground_height_m"].get<double>();

  json config = {{"images", {"left.tif", "right.tif"}},
                 {"altitude_range", {-40, 60}},
                 {"dsm", {{"like", "gt_dsm.tif"}}}};
  config["output"] = "plain";
  write_text(dir / "plain.json", config.dump());
  config["output"] = "masked";
  config["images"][cloudy] = {
      {"image", view + ".tif"},
      {"masks",
       {{{"file", clouds.filename().string()}, {"grow_px", 3}, {"height", ground_height}}}}};
  write_text(dir / "masked.json", config.dump());
  for (const char* name : {"plain", "masked"}) {
    const CommandResult r =
        run_tool("diastereo", "run --quiet " + shell_quoted(dir / (std::string(name) + ".json")));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
  }

  const ImageF gt = io::read_raster(dir / "gt_dsm.tif");
  const ImageF plain = io::read_raster(dir / "plain/dsm.tif");
  const ImageF masked = io::read_raster(dir / "masked/dsm.tif");
  const ImageU8 cloud = footprint(clouds, dir / "gt_dsm.tif");
  // Inside: the cells a few cells in from the outlines; outside: well clear of them (the
  // matching windows and the tiles' own ranges reach a little past a mask).
  const ImageU8 inside = morph(cloud, -3), outside_mask = morph(cloud, 12);
  ImageU8 outside(cloud.width(), cloud.height());
  for (std::size_t i = 0; i < outside.size(); ++i) outside.data()[i] = !outside_mask.data()[i];

  const Area plain_in = area(plain, gt, inside), masked_in = area(masked, gt, inside);
  const Area plain_out = area(plain, gt, outside), masked_out = area(masked, gt, outside);
  std::cout << "cloud in view " << cloudy << ": " << plain_in.cells << " cells under it; "
            << "without the mask " << plain_in.valid_share() << " have a height (MAE "
            << plain_in.mae() << " m, " << plain_in.off_2m << " off by > 2 m), with it "
            << masked_in.valid << "; elsewhere valid " << plain_out.valid_share() << " / "
            << masked_out.valid_share() << ", MAE " << plain_out.mae() << " / " << masked_out.mae()
            << " m\n";
  const long plain_seen = cells_seen_under_the_cloud(dir / "plain/dsm.tif", dir / (view + ".tif"),
                                                     clouds, ground_height);
  const long masked_seen = cells_seen_under_the_cloud(dir / "masked/dsm.tif", dir / (view + ".tif"),
                                                      clouds, ground_height);
  std::cout << "cells whose point the cloudy view sees under the cloud: " << plain_seen
            << " without the mask, " << masked_seen << " with it; heights in the cloud's ground "
            << "footprint " << plain_in.valid << " / " << masked_in.valid << '\n';
  ASSERT_GT(plain_in.cells, 2000);  // a cloud of some size, over the GT tile
  // Without the mask the cloud's pixels are matched and give heights under it.
  EXPECT_GT(plain_in.valid_share(), 0.1);
  EXPECT_GT(plain_seen, 1000);
  // With it, no height comes from a pixel under the cloud in that view (a single pair: its
  // ground footprint is then empty but for roofs the other side of it, seen clear of it).
  EXPECT_EQ(masked_seen, 0);
  EXPECT_LT(masked_in.valid, plain_in.valid / 20);
  // Elsewhere the DSM is the same up to the stereo's own noise: as complete, as accurate, and
  // cell for cell within centimetres for almost every cell.
  EXPECT_NEAR(masked_out.valid_share(), plain_out.valid_share(), 0.01);
  EXPECT_NEAR(masked_out.mae(), plain_out.mae(), 0.02);
  std::vector<double> d;
  for (int y = 0; y < gt.height(); ++y)
    for (int x = 0; x < gt.width(); ++x)
      if (outside(x, y) && std::isfinite(plain(x, y)) && std::isfinite(masked(x, y)))
        d.push_back(std::abs(plain(x, y) - masked(x, y)));
  ASSERT_FALSE(d.empty());
  std::sort(d.begin(), d.end());
  EXPECT_LT(d[d.size() / 2], 0.01);
  EXPECT_LT(d[d.size() * 99 / 100], 0.3);

  // run.json says which mask applied where, and how much of the image's ROI it took.
  const json run = json::parse(read_text(dir / "masked/run.json"));
  ASSERT_EQ(run["masks"].size(), 1u) << run["masks"];
  const json& row = run["masks"][0];
  EXPECT_EQ(row["image"], cloudy);
  EXPECT_EQ(row["kind"], "ground vector");
  EXPECT_GT(row["excluded_share"].get<double>(), 0.01);
  EXPECT_LT(row["excluded_share"].get<double>(), 0.2);
  EXPECT_TRUE(json::parse(read_text(dir / "plain/run.json"))["masks"].empty());
}

INSTANTIATE_TEST_SUITE_P(EitherView, CloudMask, ::testing::Values(0, 1));

// A mask over the whole image leaves its units nothing to match: they fail saying so (exit 5);
// a missing mask, or a mask OGR reads without any polygon, stops the run before any work (3).
TEST(CloudMask, BadMasksAreRefusedWithTheirReason) {
  ScratchDir dir;
  ASSERT_EQ(run_tool("synth-scene", "--preset synchronic --quiet --out " + shell_quoted(dir.path()))
                .exit_code,
            0);
  const io::RasterInfo info = io::raster_info(dir / "left.tif");
  io::write_raster(dir / "everything.tif", ImageU8(info.width, info.height, 1, 1));
  const auto run_with = [&](const json& masks, const std::string& name) {
    const json config = {{"images", {{{"image", "left.tif"}, {"masks", masks}}, "right.tif"}},
                         {"altitude_range", {-40, 60}},
                         {"output", name}};
    write_text(dir / (name + ".json"), config.dump());
    return run_tool("diastereo", "run --quiet " + shell_quoted(dir / (name + ".json")));
  };
  const CommandResult all = run_with({"everything.tif"}, "all");
  EXPECT_EQ(all.exit_code, 5) << all.err;
  EXPECT_NE(all.err.find("exclude every pixel of this tile"), std::string::npos) << all.err;
  EXPECT_FALSE(fs::exists(dir / "all/dsm.tif"));

  const CommandResult missing = run_with({"nowhere.geojson"}, "missing");
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
  EXPECT_NE(missing.err.find("nowhere.geojson"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(dir / "missing/plan.json"));

  write_text(dir / "points.geojson",
             R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
                 "geometry": {"type": "Point", "coordinates": [-81.66, 30.35]}}]})");
  const CommandResult points = run_with({"points.geojson"}, "points");
  EXPECT_EQ(points.exit_code, 3) << points.err;
  EXPECT_NE(points.err.find("Point"), std::string::npos) << points.err;

  const CommandResult wrong = run_with({{{"file", "everything.tif"}, {"grow", 2}}}, "wrong_key");
  EXPECT_EQ(wrong.exit_code, 3) << wrong.err;
  EXPECT_NE(wrong.err.find("grow"), std::string::npos) << wrong.err;
}

}  // namespace
}  // namespace diastereo::test
