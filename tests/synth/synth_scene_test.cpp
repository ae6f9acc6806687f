// Synthetic datasets as written to disk: geometry exactness, radiometric change, layout,
// determinism.

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rpc/fit.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/synth/heightfield.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/test_support.hpp"

namespace diastereo::synth {
namespace {

namespace fs = std::filesystem;

// A small version of a preset: 128 m, 256×256 views, 2×2 rays per pixel.
DatasetSpec small(const std::string& preset) {
  DatasetSpec spec = preset_spec(preset);
  spec.scene.size_m = 128;
  for (ViewSpec& v : spec.views) v.width = v.height = 256, v.supersampling = 2;
  return spec;
}

nlohmann::json make(const DatasetSpec& spec, const fs::path& dir,
                    const std::string& layout = "plain") {
  WriteSpec out{dir, true, false, layout, "SYN_001", {}};
  return write_dataset(spec, out, {"test", "0", "test", "2000-01-01T00:00:00Z"}, Execution{});
}

struct View {
  ImageF image;
  Image<double> xyz;
  rpc::RpcModel rpc;
};

View load_view(const fs::path& dir, const std::string& name) {
  return {io::read_raster(dir / (name + ".tif")),
          io::read_raster_as<double>(dir / (name + ".xyz.tif")),
          rpc::read_rpc(dir / (name + ".tif"))};
}

Point2 project_xyz(const rpc::RpcModel& m, const io::CrsTransform& to_lonlat, double e, double n,
                   double h) {
  to_lonlat.forward(e, n);
  return rpc::project(m, {e, n, h});
}

TEST(SyntheticDataset, RpcFitsTheExactCameraToAHundredthOfAPixel) {
  test::ScratchDir dir;
  const nlohmann::json doc = make(small("synchronic"), dir.path());
  for (const auto& v : doc["views"]) {
    EXPECT_LT(v["rpc_fit_check"]["max_px"].get<double>(), 0.01) << v["name"];
    EXPECT_GT(v["rpc_fit_check"]["points"].get<int>(), 1000);
  }
}

TEST(SyntheticDataset, XyzLiesOnTheSurfaceAndProjectsOntoItsPixel) {
  test::ScratchDir dir;
  const nlohmann::json doc = make(small("synchronic"), dir.path());
  const View left = load_view(dir.path(), "left");
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(doc["epsg"].get<int>()), "EPSG:4326");
  // The GT DSM is the first view's geometry: its xyz must lie on the GT surface.
  const Scene scene = generate_scene(small("synchronic").scene);
  const ImageF gt = io::read_raster(dir / "gt_dsm.tif");
  const HeightField surface(scene, gt);
  double worst_h = 0, worst_px = 0;
  int seen = 0;
  for (int y = 0; y < left.xyz.height(); y += 3)
    for (int x = 0; x < left.xyz.width(); x += 3) {
      const double e = left.xyz(x, y, 0), n = left.xyz(x, y, 1), h = left.xyz(x, y, 2);
      if (!std::isfinite(e)) continue;
      // The view sees the town continue past the GT tile: compare inside the tile only.
      const double gx = (e - scene.origin_e) / scene.spec.gsd_m,
                   gy = (scene.origin_n - n) / scene.spec.gsd_m;
      if (gx < 1 || gy < 1 || gx > scene.width - 1 || gy > scene.height - 1) continue;
      ++seen;
      worst_h = std::max(worst_h, std::abs(h - surface.height(e, n)));
      worst_px = std::max(
          worst_px, distance(project_xyz(left.rpc, to_lonlat, e, n, h), {double(x), double(y)}));
    }
  EXPECT_GT(seen, 5000);
  EXPECT_LT(worst_h, 0.05);
  EXPECT_LT(worst_px, 0.05);
}

TEST(SyntheticDataset, ExactCameraAndWrittenRpcAgreeOnRandomPoints) {
  test::ScratchDir dir;
  const DatasetSpec spec = small("diachronic");
  const nlohmann::json doc = make(spec, dir.path());
  const Scene scene = generate_scene(spec.scene);
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(scene.epsg), "EPSG:4326");
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const ViewSpec& v : spec.views) {
    const PushbroomCamera camera = view_camera(scene, v);
    const rpc::RpcModel m = rpc::read_rpc(dir / (v.name + ".tif"));
    double worst = 0;
    for (int k = 0; k < 500; ++k) {
      const double e = scene.origin_e + u(rng) * scene.width * scene.spec.gsd_m;
      const double n = scene.origin_n - u(rng) * scene.height * scene.spec.gsd_m;
      const double h = scene.min_height() + u(rng) * (scene.max_height() - scene.min_height());
      worst =
          std::max(worst, distance(camera.project({e, n, h}), project_xyz(m, to_lonlat, e, n, h)));
    }
    EXPECT_LT(worst, 0.01) << v.name;
  }
}

// Intensities of the same 3D points in both views, where both see them (no occlusion).
struct Correspondence {
  double share_seen_by_both = 0;
  double correlation = 0;
};

Correspondence correspond(const fs::path& dir, const std::string& a, const std::string& b,
                          int epsg) {
  const View va = load_view(dir, a), vb = load_view(dir, b);
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(epsg), "EPSG:4326");
  std::vector<double> ia, ib;
  int candidates = 0;
  for (int y = 0; y < va.xyz.height(); y += 2)
    for (int x = 0; x < va.xyz.width(); x += 2) {
      const double e = va.xyz(x, y, 0), n = va.xyz(x, y, 1), h = va.xyz(x, y, 2);
      if (!std::isfinite(e)) continue;
      const Point2 p = project_xyz(vb.rpc, to_lonlat, e, n, h);
      const int px = static_cast<int>(std::lround(p.x)), py = static_cast<int>(std::lround(p.y));
      if (px < 0 || py < 0 || px >= vb.xyz.width() || py >= vb.xyz.height()) continue;
      ++candidates;
      const double d =
          std::hypot(vb.xyz(px, py, 0) - e, vb.xyz(px, py, 1) - n, vb.xyz(px, py, 2) - h);
      if (d > 0.5) continue;  // b sees something else there: occluded or changed
      ia.push_back(va.image(x, y));
      ib.push_back(vb.image(px, py));
    }
  const auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  };
  const double ma = mean(ia), mb = mean(ib);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < ia.size(); ++i)
    sab += (ia[i] - ma) * (ib[i] - mb), saa += (ia[i] - ma) * (ia[i] - ma),
        sbb += (ib[i] - mb) * (ib[i] - mb);
  return {double(ia.size()) / candidates, sab / std::sqrt(saa * sbb)};
}

TEST(SyntheticDataset, DiachronicChangesRadiometryNotGeometry) {
  test::ScratchDir sync_dir, dia_dir;
  const int epsg = make(small("synchronic"), sync_dir.path())["epsg"];
  make(small("diachronic"), dia_dir.path());
  const Correspondence sync = correspond(sync_dir.path(), "left", "right", epsg);
  const Correspondence dia = correspond(dia_dir.path(), "winter", "summer", epsg);
  std::printf("synchronic: %.0f%% seen by both, r = %.2f; diachronic: %.0f%%, r = %.2f\n",
              100 * sync.share_seen_by_both, sync.correlation, 100 * dia.share_seen_by_both,
              dia.correlation);
  // Same town, exact cameras: most points seen by one view are seen by the other (the rest are
  // occlusions and, across dates, moved cars).
  EXPECT_GT(sync.share_seen_by_both, 0.7);
  EXPECT_GT(dia.share_seen_by_both, 0.7);
  // Measured: synchronic r = 0.98, diachronic (snow vs summer, other sun) r = 0.27.
  EXPECT_GT(sync.correlation, 0.9);
  EXPECT_LT(dia.correlation, 0.6);
}

TEST(SyntheticDataset, DfcLayoutReadsBackWithItsGeoreferencing) {
  test::ScratchDir dir;
  DatasetSpec spec = small("synchronic");
  spec.scene.water = true;
  const nlohmann::json doc = make(spec, dir.path(), "dfc");
  const io::RasterInfo dsm = io::raster_info(dir / "SYN_001_DSM.tif");
  ASSERT_TRUE(dsm.geotransform);
  EXPECT_EQ(dsm.epsg, doc["epsg"].get<int>());
  std::istringstream txt(test::read_text(dir / "SYN_001_DSM.txt"));
  double easting = 0, northing = 0, size = 0, gsd = 0;
  txt >> easting >> northing >> size >> gsd;
  const auto& gt = *dsm.geotransform;
  EXPECT_DOUBLE_EQ(easting, gt[0]);
  EXPECT_DOUBLE_EQ(northing, gt[3] + gt[5] * dsm.height);  // lower-left corner
  EXPECT_EQ(size, dsm.width);
  EXPECT_DOUBLE_EQ(gsd, gt[1]);
  const Image<std::uint8_t> cls = io::read_raster_as<std::uint8_t>(dir / "SYN_001_CLS.tif");
  std::set<int> codes(cls.values().begin(), cls.values().end());
  for (int c : codes) EXPECT_TRUE(c == 2 || c == 5 || c == 6 || c == 9) << c;
  EXPECT_TRUE(codes.count(6) && codes.count(5) && codes.count(2) && codes.count(9));
}

TEST(SyntheticDataset, ByteIdenticalWhateverTheThreadCount) {
  test::ScratchDir one, two;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  make(small("diachronic"), one.path());
  omp_set_num_threads(std::max(2, saved));
  make(small("diachronic"), two.path());
  omp_set_num_threads(saved);
  for (const char* f :
       {"gt_dsm.tif", "gt_cls.tif", "winter.tif", "summer.tif", "winter.xyz.tif", "summer.xyz.tif"})
    EXPECT_EQ(test::read_text(one / f), test::read_text(two / f)) << f;
}

TEST(SyntheticDataset, BuildingChangeRemovesOneBuilding) {
  test::ScratchDir dir;
  DatasetSpec spec = small("diachronic");
  spec.views[0].building_absent = true;  // not built yet in winter, standing in summer
  const nlohmann::json doc = make(spec, dir.path());
  const nlohmann::json winter = io::read_sidecar(dir / "winter.json", "synthetic_view");
  ASSERT_EQ(winter["absent_buildings"].size(), 1u);
  const nlohmann::json summer = io::read_sidecar(dir / "summer.json", "synthetic_view");
  EXPECT_TRUE(summer["absent_buildings"].empty());
}

TEST(SyntheticDataset, ImpossibleSpecsAreRefused) {
  test::ScratchDir dir;
  DatasetSpec spec = small("synchronic");
  spec.views[0].sun_elevation_deg = -10.0;
  spec.views[0].sun_azimuth_deg = 100.0;
  EXPECT_THROW(make(spec, dir.path()), Error);
  spec = small("synchronic");
  spec.views[1].name = spec.views[0].name;
  EXPECT_THROW(make(spec, dir.path()), Error);
  spec = small("synchronic");
  spec.scene.size_m = -5;
  EXPECT_THROW(make(spec, dir.path()), Error);
  EXPECT_THROW(apply_overrides(small("synchronic"),
                               nlohmann::json::parse(R"({"scene": {"sise_m": 10}})"), "x.json"),
               Error);
}

TEST(SyntheticDataset, JsonSpecRoundTrips) {
  const DatasetSpec spec = preset_spec("diachronic");
  const DatasetSpec back = apply_overrides(preset_spec("synchronic"), to_json(spec), "round trip");
  EXPECT_EQ(to_json(back)["scene"], to_json(spec)["scene"]);
  EXPECT_EQ(to_json(back)["views"], to_json(spec)["views"]);
}

}  // namespace
}  // namespace diastereo::synth

namespace diastereo::synth {
namespace {

TEST(SyntheticDataset, PointingBiasGoesIntoTheWrittenRpcOnly) {
  test::ScratchDir dir;
  DatasetSpec spec = small("synchronic");
  spec.views[1].rpc_bias_x_px = 2.5;
  spec.views[1].rpc_bias_y_px = -1.25;
  spec.views[1].rpc_rotation_deg = 0.01;
  const nlohmann::json doc = make(spec, dir.path());
  const View right = load_view(dir.path(), "right");
  const rpc::RpcModel truth = rpc::read_rpc(dir / "right.true_rpc.json");
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(doc["epsg"].get<int>()), "EPSG:4326");
  const double cx = 127.5, cy = 127.5, a = 0.01 * M_PI / 180;
  double worst_true = 0, worst_biased = 0;
  for (int y = 0; y < 256; y += 17)
    for (int x = 0; x < 256; x += 17) {
      const double e = right.xyz(x, y, 0), n = right.xyz(x, y, 1), h = right.xyz(x, y, 2);
      if (!std::isfinite(e)) continue;
      // The image was rendered with the exact camera: the true RPC finds the pixel...
      worst_true = std::max(
          worst_true, distance(project_xyz(truth, to_lonlat, e, n, h), {double(x), double(y)}));
      // ...and the written one is off by the rotation about the centre plus the shift.
      const Point2 expected{cx + std::cos(a) * (x - cx) - std::sin(a) * (y - cy) + 2.5,
                            cy + std::sin(a) * (x - cx) + std::cos(a) * (y - cy) - 1.25};
      worst_biased =
          std::max(worst_biased, distance(project_xyz(right.rpc, to_lonlat, e, n, h), expected));
    }
  EXPECT_LT(worst_true, 0.05);
  EXPECT_LT(worst_biased, 0.05);
  EXPECT_FALSE(std::filesystem::exists(dir / "left.true_rpc.json"));  // no bias, no second RPC
}

TEST(SyntheticDataset, ImagesCarryAcquisitionTimeAndRgbOnRequest) {
  test::ScratchDir dir;
  DatasetSpec spec = small("synchronic");
  spec.views[0].rgb = true;
  make(spec, dir.path());
  const io::RasterInfo left = io::raster_info(dir / "left.tif", {""});
  EXPECT_EQ(left.band_count(), 3);
  EXPECT_EQ(left.bands[0].type, io::PixelType::UInt16);
  EXPECT_EQ(left.metadata.at("").at("TIFFTAG_DATETIME"), "2015:10:15 16:05:00");
  const Image<std::uint16_t> right = io::read_raster_as<std::uint16_t>(dir / "right.tif");
  EXPECT_EQ(right.bands(), 1);
  const auto [lo, hi] = std::minmax_element(right.values().begin(), right.values().end());
  EXPECT_LE(*hi, 2047);  // 11-bit
  EXPECT_GT(*hi - *lo, 500);
}

// The multidate geometry is drawn in a fixed order: the same scene from every compiler. (Drawn
// as two arguments of one call, clang and GCC once rendered different views from one seed.)
TEST(SyntheticDataset, MultidateGeometryIsTheSameFromEveryCompiler) {
  const DatasetSpec d = preset_spec("multidate", 4);
  ASSERT_EQ(d.views.size(), 4u);
  const double expected[4][2] = {{9.73001742759038, 191.144887802066},
                                 {27.460309510486585, 308.0906342012285},
                                 {16.760214161093167, 358.686838273357},
                                 {29.946298526131425, 228.6784956140636}};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(d.views[k].incidence_deg, expected[k][0], 1e-12) << d.views[k].name;
    EXPECT_NEAR(d.views[k].azimuth_deg, expected[k][1], 1e-12) << d.views[k].name;
  }
}

}  // namespace
}  // namespace diastereo::synth
