// The RPC maths on every real sensor file: localization/projection round trips over each
// image and altitude range, and agreement with GDAL's RPC transformer. Each test prints the
// measured worst errors per sensor (the figures the foundation issue asks for).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "diastereo/rpc/read.hpp"
#include "diastereo/rpc/summary.hpp"
#include "rpc/gdal_reference.hpp"
#include "support/test_support.hpp"

namespace diastereo::rpc {
namespace {

struct SensorFile {
  const char* label;
  const char* path;
  std::optional<int> model_index;
};

const SensorFile kFiles[] = {
    {"WorldView-3 (DFC2019 JSON)", "rpc/JAX_068_001_RGB.json", {}},
    {"IKONOS", "rpc/rpc_IKONOS.txt", {}},
    {"Planet L1A", "rpc/rpc_PLANET_L1A.txt", {}},
    {"Planet L1B", "rpc/rpc_PLANET_L1B.txt", {}},
    {"SkySat", "rpc/20191015_073816_ssc1d3_0011_basic_l1a_panchromatic_dn_RPC.TXT", {}},
    {"Pleiades (DIMAP)", "rpc/rpc_PLEIADES.xml", {}},
    {"SPOT6 (DIMAP)", "rpc/rpc_SPOT6.xml", {}},
    {"WorldView-1", "rpc/rpc_WV1.xml", {}},
    {"WorldView-2", "rpc/rpc_WV2.xml", {}},
    {"WorldView-3", "rpc/rpc_WV3.xml", {}},
    {"EnMAP band 1",
     "rpc/ENMAP01-____L1B-DT0000001011_20220609T081225Z_001_V010111_20230119T143357Z-METADATA.XML",
     1},
    {"Pleiades img_01.tif", "pleiades_pair/img_01.tif", {}},
    {"Pleiades img_02.tif", "pleiades_pair/img_02.tif", {}},
};

class RealSensor : public ::testing::TestWithParam<SensorFile> {
 protected:
  RpcModel load() {
    const std::filesystem::path path = test::data_file(GetParam().path);
    if (path.empty()) return {};
    return read_rpc(path, {GetParam().model_index});
  }
  bool missing() const { return test::data_file(GetParam().path).empty(); }
};

// 11 × 11 pixels over the image domain × 5 heights over the RPC's altitude range.
struct GridPoint {
  Point2 pixel;
  double h;
};
std::vector<GridPoint> grid(const RpcModel& m) {
  const ImageDomain d = image_domain(m);
  std::vector<GridPoint> out;
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j <= 10; ++j)
      for (int i = 0; i <= 10; ++i)
        out.push_back(
            {{d.x_min + (d.x_max - d.x_min) * i / 10.0, d.y_min + (d.y_max - d.y_min) * j / 10.0},
             m.alt_offset + m.alt_scale * (k / 2.0 - 1.0)});
  return out;
}

TEST_P(RealSensor, LocalizeThenProjectRoundTripsBelowAMicroPixel) {
  if (missing()) GTEST_SKIP() << test::missing_data_message(GetParam().path);
  const RpcModel m = load();
  double worst = 0;
  int failed = 0, total = 0;
  for (const GridPoint& g : grid(m)) {
    const Localization ground = localize(m, g.pixel, g.h);
    ++total;
    if (!ground.converged) {
      ++failed;
      continue;
    }
    worst = std::max(worst, distance(project(m, {ground.lon, ground.lat, g.h}), g.pixel));
  }
  std::printf("[ round trip ] %-28s worst %.2e px over %d points, %d did not converge\n",
              GetParam().label, worst, total, failed);
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(failed, 0);
}

TEST_P(RealSensor, AgreesWithGdalRpcTransformer) {
  if (missing()) GTEST_SKIP() << test::missing_data_message(GetParam().path);
  const RpcModel m = load();
  // GDAL stops its localization at this image error; 1e-6 px makes its answer exact to ~1e-12°.
  const test::GdalRpcTransformer gdal(m, 1e-6);
  double worst_projection_px = 0, worst_localization_deg = 0;
  int compared = 0;
  for (const GridPoint& g : grid(m)) {
    const Localization ours = localize(m, g.pixel, g.h);
    if (!ours.converged) continue;
    double px = 0, ln = 0, lon = 0, lat = 0;
    ASSERT_TRUE(gdal.project(ours.lon, ours.lat, g.h, px, ln));
    const Point2 projected = project(m, {ours.lon, ours.lat, g.h});
    // GDAL pixel = ours + 0.5 (gdal_reference.hpp).
    worst_projection_px =
        std::max(worst_projection_px, std::hypot(px - 0.5 - projected.x, ln - 0.5 - projected.y));
    if (!gdal.localize(g.pixel.x + 0.5, g.pixel.y + 0.5, g.h, lon, lat)) continue;
    worst_localization_deg =
        std::max({worst_localization_deg, std::abs(lon - ours.lon), std::abs(lat - ours.lat)});
    ++compared;
  }
  std::printf("[ GDAL       ] %-28s projection %.2e px, localization %.2e deg over %d points\n",
              GetParam().label, worst_projection_px, worst_localization_deg, compared);
  EXPECT_GT(compared, 500);
  EXPECT_LT(worst_projection_px, 1e-4);
  EXPECT_LT(worst_localization_deg, 1e-7);
}

INSTANTIATE_TEST_SUITE_P(AllSensors, RealSensor, ::testing::ValuesIn(kFiles),
                         [](const ::testing::TestParamInfo<SensorFile>& info) {
                           std::string name = info.param.label;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

}  // namespace
}  // namespace diastereo::rpc
