// mask::ImageMask (mask/mask.hpp): which pixels a raster or a polygon file excludes, in the image
// grid and on the ground through an RPC, grown and shrunk; and the files it refuses.

#include "diastereo/mask/mask.hpp"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogrsf_frmts.h>

#include <cmath>

#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;

std::size_t count(const ImageU8& m) {
  std::size_t n = 0;
  for (std::uint8_t v : m.values()) n += v != 0;
  return n;
}

// A shapefile without .prj (no CRS: image pixel coordinates) holding `rings` as one polygon.
void write_image_polygon(const fs::path& path, const std::vector<std::vector<Point2>>& rings) {
  GDALAllRegister();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("ESRI Shapefile");
  GDALDatasetUniquePtr ds(driver->Create(path.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
  OGRLayer* layer = ds->CreateLayer("mask", nullptr, wkbPolygon, nullptr);
  OGRPolygon polygon;
  for (const auto& ring : rings) {
    OGRLinearRing r;
    for (const Point2& p : ring) r.addPoint(p.x, p.y);
    r.closeRings();
    polygon.addRing(&r);
  }
  OGRFeature feature(layer->GetLayerDefn());
  feature.SetGeometry(&polygon);
  ASSERT_EQ(layer->CreateFeature(&feature), OGRERR_NONE);
}

std::vector<Point2> square(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(ImageMask, PolygonInImageCoordinatesExcludesThePixelsWhoseCentreIsInside) {
  ScratchDir dir;
  // Corners at whole numbers: pixels 10..29 × 20..39, less the hole's 14..15 × 24..25.
  write_image_polygon(dir / "m.shp", {square(10, 20, 30, 40), square(14, 24, 16, 26)});
  const mask::ImageMask m({{dir / "m.shp", 0, std::nullopt}}, {64, 64}, {});
  const ImageU8 all = m.excluded({0, 0, 64, 64});
  EXPECT_EQ(count(all), 20u * 20u - 4u);
  EXPECT_TRUE(all(10, 20) && all(29, 39) && !all(9, 20) && !all(30, 39) && !all(10, 40));
  EXPECT_FALSE(all(14, 24) || all(15, 25));
  EXPECT_EQ(m.kind(0), "vector");
  // A window gives the same pixels at their place in it.
  const ImageU8 part = m.excluded({25, 35, 10, 10});
  EXPECT_EQ(count(part), 5u * 5u);
  EXPECT_TRUE(part(0, 0) && part(4, 4) && !part(5, 0));
  // blank() makes them NaN in every band and counts them.
  ImageF pixels(64, 64, 2, 1.0f);
  EXPECT_EQ(m.blank(pixels, {0, 0, 64, 64}), 396u);
  EXPECT_TRUE(std::isnan(pixels(10, 20, 1)) && pixels(9, 20, 0) == 1.0f);
}

TEST(ImageMask, GrowAndShrinkByADiscOfPixels) {
  ScratchDir dir;
  write_image_polygon(dir / "m.shp", {square(20, 20, 40, 40)});
  const auto excluded = [&](int grow) {
    return count(mask::ImageMask({{dir / "m.shp", grow, std::nullopt}}, {64, 64}, {})
                     .excluded({0, 0, 64, 64}));
  };
  EXPECT_EQ(excluded(-3), 14u * 14u);  // a square shrinks to a square
  // Grown by 3 (Euclidean, pixel centres): the 20 × 20 square, 4 bands of 20 × 3, and at each
  // corner the 4 pixels (1..2, 1..2) off it within 3 px of its corner pixel; a square grow
  // would add 9 per corner.
  EXPECT_EQ(excluded(3), 400u + 240u + 4u * 4u);
  EXPECT_EQ(excluded(0), 400u);
  // A window sees the grown edge of a polygon outside it.
  const ImageU8 edge =
      mask::ImageMask({{dir / "m.shp", 3, std::nullopt}}, {64, 64}, {}).excluded({40, 20, 10, 20});
  EXPECT_EQ(count(edge), 3u * 20u);
}

TEST(ImageMask, GroundPolygonIsPlacedThroughTheRpcAtItsHeight) {
  DIASTEREO_REQUIRE_DATA(rpc_file, "rpc/rpc_PLEIADES.xml");
  const rpc::RpcModel model = rpc::read_rpc(rpc_file);
  ScratchDir dir;
  // A lon/lat polygon made from the image square 100..150 × 200..260 (corners) at height 50.
  std::string ring;
  for (const Point2& c : square(100, 200, 150, 260)) {
    const rpc::Localization g = rpc::localize(model, {c.x - 0.5, c.y - 0.5}, 50);
    ASSERT_TRUE(g.converged);
    ring += (ring.empty() ? "" : ", ") + std::string("[") + std::to_string(g.lon) + ", " +
            std::to_string(g.lat) + "]";
  }
  const std::string first = ring.substr(0, ring.find(']') + 1);
  write_text(dir / "m.geojson",
             R"({"type": "Polygon", "coordinates": [[)" + ring + ", " + first + "]]}");
  mask::Placement placement;
  placement.rpc = model;
  placement.height = 50;
  const mask::ImageMask m({{dir / "m.geojson", 0, std::nullopt}}, {1000, 1000}, placement);
  EXPECT_EQ(m.kind(0), "ground vector");
  const ImageU8 e = m.excluded({0, 0, 400, 400});
  // std::to_string keeps 6 decimals (~0.1 m): the corners come back within a pixel.
  EXPECT_NEAR(double(count(e)), 50.0 * 60.0, 50.0 + 60.0 + 4);
  EXPECT_TRUE(e(101, 201) && e(148, 258) && !e(97, 230) && !e(125, 263));
  // Placed at another height it moves (the point of "height" for ground masks).
  mask::MaskFile high{dir / "m.geojson", 0, 550.0};
  const ImageU8 moved = mask::ImageMask({high}, {1000, 1000}, placement).excluded({0, 0, 400, 400});
  std::size_t overlap = 0;
  for (std::size_t i = 0; i < e.size(); ++i) overlap += e.data()[i] && moved.data()[i];
  EXPECT_LT(overlap, count(e) / 2);
}

TEST(ImageMask, RasterInTheImageGridOrRefusedWithoutACrs) {
  ScratchDir dir;
  ImageU8 raster(32, 16, 1, 0);
  for (int x = 4; x < 8; ++x) raster(x, 3) = 255;
  io::write_raster(dir / "m.tif", raster);
  const mask::ImageMask m({{dir / "m.tif", 0, std::nullopt}}, {32, 16}, {});
  EXPECT_EQ(m.kind(0), "raster");
  const ImageU8 e = m.excluded({2, 2, 10, 4});
  EXPECT_EQ(count(e), 4u);
  EXPECT_TRUE(e(2, 1) && e(5, 1) && !e(6, 1));
  // Windows beyond the image see nothing of it (a grown mask reads past the edges).
  EXPECT_EQ(count(m.excluded({-5, -5, 5, 5})), 0u);
  const Error other = error_from([&] { mask::ImageMask({{dir / "m.tif", 0, {}}}, {64, 64}, {}); });
  EXPECT_EQ(other.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(other.what()).find("32 x 16"), std::string::npos) << other.what();
}

TEST(ImageMask, FilesThatAreNoMaskAreRefusedNamingThem) {
  ScratchDir dir;
  const auto refused = [&](const fs::path& file, const std::string& says) {
    const Error e = error_from([&] { mask::ImageMask({{file, 0, {}}}, {64, 64}, {}); });
    EXPECT_EQ(e.kind(), ErrorKind::Input) << e.what();
    EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  };
  refused(dir / "absent.geojson", "not found");
  write_text(dir / "notes.txt", "clouds, somewhere\n");
  refused(dir / "notes.txt", "neither a raster");
  write_text(dir / "line.geojson",
             R"({"type": "LineString", "coordinates": [[-81.6, 30.3], [-81.5, 30.4]]})");
  refused(dir / "line.geojson", "Line String");
  write_text(dir / "square.geojson",
             R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]})");
  refused(dir / "square.geojson", "RPC");  // on the ground, and no RPC to place it with
}

// A CRS PROJ cannot bring to lon/lat (a local engineering grid) is refused naming the file,
// not read as image coordinates.
TEST(ImageMask, ACrsThatCannotReachLonLatIsRefused) {
  DIASTEREO_REQUIRE_DATA(rpc_file, "rpc/rpc_PLEIADES.xml");
  ScratchDir dir;
  write_image_polygon(dir / "site.shp", {square(10, 20, 30, 40)});
  write_text(dir / "site.prj", R"(LOCAL_CS["site grid",UNIT["metre",1]])");
  mask::Placement placement;
  placement.rpc = rpc::read_rpc(rpc_file);
  const Error e = error_from([&] {
    mask::ImageMask({{dir / "site.shp", 0, {}}}, {64, 64}, placement);
  });
  EXPECT_EQ(e.kind(), ErrorKind::Input) << e.what();
  EXPECT_NE(std::string(e.what()).find("site"), std::string::npos) << e.what();
}

TEST(MaskFile, CommandLineAndConfigForms) {
  const mask::MaskFile a = mask::parse_mask_argument("clouds.gml:4", "--left-mask");
  EXPECT_EQ(a.file.filename(), "clouds.gml");
  EXPECT_EQ(a.grow_px, 4);
  EXPECT_EQ(mask::parse_mask_argument("water.tif:-2", "--mask").grow_px, -2);
  // A colon not followed by a number belongs to the name.
  EXPECT_EQ(mask::parse_mask_argument("a:b.tif", "--mask").file.filename(), "a:b.tif");
  EXPECT_EQ(error_from([] { mask::parse_mask_argument(":3", "--mask"); }).kind(), ErrorKind::Usage);

  const mask::MaskFile b = mask::mask_file_from_json(
      nlohmann::json{{"file", "m.geojson"}, {"grow_px", 2}, {"height", 12.5}}, "/data", "cfg");
  EXPECT_EQ(b.file, fs::path("/data/m.geojson"));
  EXPECT_EQ(b.grow_px, 2);
  EXPECT_EQ(b.height, 12.5);
  EXPECT_EQ(mask::mask_file_from_json("x.tif", "/data", "cfg").file, fs::path("/data/x.tif"));
  for (const nlohmann::json& bad :
       {nlohmann::json{{"file", "m.tif"}, {"grow", 2}}, nlohmann::json{{"grow_px", 2}},
        nlohmann::json{{"file", "m.tif"}, {"grow_px", 1.5}}, nlohmann::json(3)})
    EXPECT_EQ(error_from([&] { mask::mask_file_from_json(bad, "/data", "cfg"); }).kind(),
              ErrorKind::Input)
        << bad;
  EXPECT_EQ(mask::to_json(b),
            (nlohmann::json{{"file", "/data/m.geojson"}, {"grow_px", 2}, {"height", 12.5}}));
}

}  // namespace
}  // namespace diastereo::test
