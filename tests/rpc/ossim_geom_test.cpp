// OSSIM keyword lists (.geom) and CNES pixel-offset crops, on the CNES Ventoux pair
// (../shared/data/cnes_ventoux): the .geom against the DIMAP file of the same model, the crop's
// place against shareloc's own localisation test value, RPC00A order, and the refusals.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/model.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::rpc {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

std::string text_of(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Replaces the value of `key` in a keyword list (or removes the line when `value` is empty).
std::string with_value(const std::string& geom, const std::string& key, const std::string& value) {
  std::istringstream in(geom);
  std::ostringstream out;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) {
      if (!value.empty()) out << key << ":  " << value << '\n';
      continue;
    }
    out << line << '\n';
  }
  return out.str();
}

// The largest pixel distance between two models' projections over the product and its heights.
double largest_projection_gap(const RpcModel& a, const RpcModel& b) {
  double gap = 0;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (const double h : {a.min_altitude(), a.alt_offset, a.max_altitude()}) {
        const GeoPoint g{a.lon_offset + a.lon_scale * (i / 5.0 - 1),
                         a.lat_offset + a.lat_scale * (j / 5.0 - 1), h};
        const Point2 p = project(a, g), q = project(b, g);
        gap = std::max(gap, std::hypot(p.x - q.x, p.y - q.y));
      }
  return gap;
}

TEST(OssimGeom, IsTheModelOfItsDimapFile) {
  DIASTEREO_REQUIRE_DATA(geom, "cnes_ventoux/left_image.geom");
  DIASTEREO_REQUIRE_DATA(dimap, "cnes_ventoux/RPC_PHR1B_P_201308051042194_SEN_690908101-001.XML");
  const RpcModel from_geom = read_rpc(geom), from_dimap = read_rpc(dimap);
  EXPECT_EQ(from_geom.format, format_name::kOssimGeom);
  EXPECT_EQ(from_geom.sensor, "PHR 1B");
  ASSERT_TRUE(from_geom.image_size);
  EXPECT_EQ(*from_geom.image_size, (std::array<int, 2>{39182, 41801}));
  // Both in our 0-based pixel-centre convention: the .geom's 21109.5 is DIMAP's 21110.5 − 1.
  EXPECT_DOUBLE_EQ(from_geom.row_offset, from_dimap.row_offset);
  EXPECT_LT(largest_projection_gap(from_geom, from_dimap), 1e-3);
}

// shareloc's tests/geofunctions/test_localization.py (test_localize_direct_rpc): the centre of
// the crop's first pixel, localised through the DIMAP file's direct (image → ground) model onto
// the SRTM tile, is at (5.193406151946084, 44.20805807814395, 503.51202179 m).
constexpr GeoPoint kFirstPixelCentre{5.193406151946084, 44.20805807814395, 503.51202179};

// The DIMAP model given for the crop, localised as shareloc does (its direct coefficients) at
// the crop's pixel (0, 0) and that height, lands on that point to 1e-7 degree (measured: 1e-8 in
// longitude, 3e-8 in latitude, 3 mm: shareloc's DEM intersection stops within centimetres of
// height along the line of sight): the crop offset and its half pixel are the ones shareloc
// uses. A half-pixel slip would be 0.25 m, 2e-6 degree.
TEST(OssimGeom, CropOfADimapModelLocalisesAsShareloc) {
  DIASTEREO_REQUIRE_DATA(image, "cnes_ventoux/left_image.tif");
  DIASTEREO_REQUIRE_DATA(dimap, "cnes_ventoux/RPC_PHR1B_P_201308051042194_SEN_690908101-001.XML");
  const RpcModel crop = image_rpc(image, dimap);
  ASSERT_TRUE(crop.crop_offset);
  ASSERT_TRUE(crop.inverse);
  LocalizeOptions direct;
  direct.use_inverse_coefficients = true;
  const Localization g = localize(crop, {0, 0}, kFirstPixelCentre.h, direct);
  EXPECT_NEAR(g.lon, kFirstPixelCentre.lon, 1e-7);
  EXPECT_NEAR(g.lat, kFirstPixelCentre.lat, 1e-7);
}

// The .geom beside the crop: the product's ground → image model shifted by the crop's pixel
// offset. Projected through it the same ground point is the crop's pixel (0, 0) within 0.01 px,
// the agreement of the DIMAP file's direct and inverse fits (0.002 and 0.006 px here).
TEST(OssimGeom, CropTakesTheProductModelShiftedByItsPixelOffset) {
  DIASTEREO_REQUIRE_DATA(image, "cnes_ventoux/left_image.tif");
  const RpcModel crop = read_rpc_from_raster(image);  // finds left_image.geom beside it
  ASSERT_TRUE(crop.crop_offset);
  EXPECT_EQ(*crop.crop_offset, (std::array<double, 2>{5000, 5000}));
  ASSERT_TRUE(crop.image_size);
  EXPECT_EQ(*crop.image_size, (std::array<int, 2>{500, 500}));
  const Point2 first = project(crop, kFirstPixelCentre);
  EXPECT_NEAR(first.x, 0.0, 0.01);
  EXPECT_NEAR(first.y, 0.0, 0.01);
  // image_rpc with the .geom named gives the same, and so does read_rpc on the image.
  EXPECT_EQ(image_rpc(image, fs::path(image).replace_extension(".geom")), crop);
  EXPECT_EQ(read_rpc(image), crop);
  // The .geom alone knows no crop: the product's model.
  const RpcModel product = read_rpc(fs::path(image).replace_extension(".geom"));
  EXPECT_FALSE(product.crop_offset);
  const Point2 in_product = project(product, kFirstPixelCentre);
  EXPECT_NEAR(in_product.x, 5000.0, 0.01);
  EXPECT_NEAR(in_product.y, 5000.0, 0.01);
}

TEST(OssimGeom, BiasedFileMovesTheLinesBySixty) {
  DIASTEREO_REQUIRE_DATA(right, "cnes_ventoux/right_image.geom");
  DIASTEREO_REQUIRE_DATA(biased, "cnes_ventoux/right_image_bias.geom");
  const RpcModel a = read_rpc(right), b = read_rpc(biased);
  EXPECT_NEAR(std::abs(b.row_offset - a.row_offset), 60.0, 1e-9);
  const GeoPoint g{a.lon_offset, a.lat_offset, a.alt_offset};
  EXPECT_NEAR(std::abs(project(b, g).y - project(a, g).y), 60.0, 1e-6);
  EXPECT_NEAR(project(b, g).x, project(a, g).x, 1e-9);
}

// OSSIM's RPC00A order (polynomial_format A) holds the same terms in another order: the same
// model written in it reads back to the same coefficients. A file written with A but read as B
// would project elsewhere, which the second half shows.
TEST(OssimGeom, Rpc00aOrderIsReorderedToRpc00b) {
  DIASTEREO_REQUIRE_DATA(geom, "cnes_ventoux/left_image.geom");
  const std::string b_text = text_of(geom);
  const RpcModel b = read_rpc(geom);
  constexpr std::array<int, 20> a_to_b{0, 1,  2,  3,  4,  5,  6,  10, 7,  8,
                                       9, 11, 14, 17, 12, 15, 18, 13, 16, 19};
  std::string a_text = with_value(b_text, "polynomial_format", "A");
  const auto write_a = [&](const char* stem, const Polynomial& c) {
    for (int i = 0; i < 20; ++i) {
      std::ostringstream v;
      v.precision(17);
      v << c[a_to_b[i]];
      a_text = with_value(a_text, std::string(stem) + (i < 10 ? "_0" : "_") + std::to_string(i),
                          v.str());
    }
  };
  write_a("line_num_coeff", b.row_num), write_a("line_den_coeff", b.row_den);
  write_a("samp_num_coeff", b.col_num), write_a("samp_den_coeff", b.col_den);
  ScratchDir dir;
  test::write_text(dir / "a.geom", a_text);
  const RpcModel a = read_rpc(dir / "a.geom");
  EXPECT_EQ(a.row_num, b.row_num);
  EXPECT_EQ(a.col_den, b.col_den);
  test::write_text(dir / "a_as_b.geom", with_value(a_text, "polynomial_format", "B"));
  EXPECT_GT(largest_projection_gap(b, read_rpc(dir / "a_as_b.geom")), 1.0);
}

TEST(OssimGeom, BadFilesAreRefusedNamingTheProblem) {
  DIASTEREO_REQUIRE_DATA(geom, "cnes_ventoux/left_image.geom");
  const std::string text = text_of(geom);
  ScratchDir dir;
  const auto refusal = [&](const std::string& content) {
    test::write_text(dir / "bad.geom", content);
    const Error e = test::error_from([&] { read_rpc(dir / "bad.geom"); });
    EXPECT_EQ(e.kind(), ErrorKind::Input);
    return std::string(e.what());
  };
  EXPECT_NE(refusal(with_value(text, "samp_den_coeff_13", "")).find("samp_den_coeff_13"),
            std::string::npos);
  EXPECT_NE(refusal(with_value(text, "type", "ossimCoarseGridModel")).find("ossimCoarseGridModel"),
            std::string::npos);
  EXPECT_NE(refusal(with_value(text, "polynomial_format", "C")).find("polynomial_format"),
            std::string::npos);
  EXPECT_NE(refusal(with_value(text, "line_scale", "abc")).find("line_scale"), std::string::npos);
}

// Only a pure pixel offset without a CRS is a crop; a georeferenced image or the identity is not.
TEST(OssimGeom, OnlyAPurePixelOffsetIsACrop) {
  ScratchDir dir;
  const ImageF image(4, 3, 1, 1.f);
  const auto offset_of = [&](const io::WriteOptions& o) {
    io::write_raster(dir / "i.tif", image, o);
    return crop_pixel_offset(dir / "i.tif");
  };
  io::WriteOptions o;
  o.geotransform = std::array<double, 6>{120, 1, 0, 35.5, 0, 1};
  EXPECT_EQ(offset_of(o), (std::array<double, 2>{120, 35.5}));
  o.geotransform = std::array<double, 6>{0, 1, 0, 0, 0, 1};
  EXPECT_FALSE(offset_of(o));
  o.geotransform = std::array<double, 6>{120, 2, 0, 35, 0, 2};
  EXPECT_FALSE(offset_of(o));
  o.geotransform = std::array<double, 6>{500000, 1, 0, 4000000, 0, 1};
  o.crs = "EPSG:32631";
  EXPECT_FALSE(offset_of(o));
}

}  // namespace
}  // namespace diastereo::rpc
