// Reading: values, windows, band order, nodata, and every refusal with its kind and the file
// name in the message. Fixtures are written with write_raster (whose own tests check the file).

#include <gdal.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::io {
namespace {
namespace fs = std::filesystem;
using test::ScratchDir;

using test::error_from;

// v = 1000 * y + x + 1e6 * band: any pixel says where it came from, exactly, in float32.
Image<float> position_pattern(int width, int height, int bands) {
  Image<float> image(width, height, bands);
  for (int b = 0; b < bands; ++b)
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) image(x, y, b) = 1000.0f * y + x + 1e6f * b;
  return image;
}

float expected_at(int x, int y, int band_number) {
  return 1000.0f * y + x + 1e6f * (band_number - 1);
}

TEST(RasterRead, WholeImageKeepsEveryValueAndReportsInfo) {
  ScratchDir dir;
  const fs::path path = dir / "pattern.tif";
  write_raster(path, position_pattern(300, 260, 2));

  const RasterInfo info = raster_info(path);
  EXPECT_EQ(info.driver, "GTiff");
  EXPECT_EQ(info.width, 300);
  EXPECT_EQ(info.height, 260);
  ASSERT_EQ(info.band_count(), 2);
  EXPECT_EQ(info.bands[0].type, PixelType::Float32);
  ASSERT_TRUE(info.bands[1].nodata.has_value());
  EXPECT_TRUE(std::isnan(*info.bands[1].nodata));
  EXPECT_FALSE(info.geotransform.has_value());
  EXPECT_TRUE(info.crs_wkt.empty());

  const Image<float> image = read_raster(path);
  ASSERT_EQ(image.width(), 300);
  ASSERT_EQ(image.height(), 260);
  ASSERT_EQ(image.bands(), 2);
  EXPECT_EQ(image.values(), position_pattern(300, 260, 2).values());
}

TEST(RasterRead, WindowCornersAreTheRightPixels) {
  ScratchDir dir;
  const fs::path path = dir / "pattern.tif";
  write_raster(path, position_pattern(600, 400, 1));

  const Window window{100, 50, 200, 30};
  const Image<float> image = read_raster(path, {.bands = {}, .window = window});
  ASSERT_EQ(image.width(), 200);
  ASSERT_EQ(image.height(), 30);
  EXPECT_EQ(image(0, 0), expected_at(100, 50, 1));
  EXPECT_EQ(image(199, 0), expected_at(299, 50, 1));
  EXPECT_EQ(image(0, 29), expected_at(100, 79, 1));
  EXPECT_EQ(image(199, 29), expected_at(299, 79, 1));
}

TEST(RasterRead, WindowTouchingTheBottomRightEdgeIsInside) {
  ScratchDir dir;
  const fs::path path = dir / "pattern.tif";
  write_raster(path, position_pattern(40, 30, 1));
  const Image<float> image = read_raster(path, {.bands = {}, .window = Window{35, 27, 5, 3}});
  EXPECT_EQ(image(4, 2), expected_at(39, 29, 1));
}

TEST(RasterRead, BandsComeInTheRequestedOrder) {
  ScratchDir dir;
  const fs::path path = dir / "three.tif";
  write_raster(path, position_pattern(50, 40, 3));

  const Image<float> image = read_raster(path, {.bands = {3, 1}, .window = Window{10, 5, 20, 10}});
  ASSERT_EQ(image.bands(), 2);
  EXPECT_EQ(image(0, 0, 0), expected_at(10, 5, 3));
  EXPECT_EQ(image(19, 9, 0), expected_at(29, 14, 3));
  EXPECT_EQ(image(0, 0, 1), expected_at(10, 5, 1));
  EXPECT_EQ(image(19, 9, 1), expected_at(29, 14, 1));
}

TEST(RasterRead, DeclaredInt16SentinelBecomesNaN) {
  ScratchDir dir;
  const fs::path path = dir / "dem.tif";
  Image<std::int16_t> dem(8, 6, 1, 120);
  dem(2, 3) = -9999;
  dem(7, 5) = -9999;
  dem(0, 0) = -9998;
  write_raster(path, dem, {.nodata = -9999.0});

  EXPECT_EQ(raster_info(path).bands[0].nodata, -9999.0);
  const Image<float> heights = read_raster(path);
  EXPECT_TRUE(std::isnan(heights(2, 3)));
  EXPECT_TRUE(std::isnan(heights(7, 5)));
  EXPECT_EQ(heights(0, 0), -9998.0f);
  EXPECT_EQ(heights(1, 0), 120.0f);
  // The native read keeps the sentinel: it is data, not NaN, in an integer type.
  EXPECT_EQ(read_raster_as<std::int16_t>(path)(2, 3), -9999);
}

TEST(RasterRead, DeclaredZeroIsNodataOnlyWhenDeclared) {
  ScratchDir dir;
  Image<std::uint16_t> image(4, 4, 1, 500);
  image(1, 1) = 0;
  write_raster(dir / "declared.tif", image, {.nodata = 0.0});
  write_raster(dir / "plain.tif", image);
  EXPECT_TRUE(std::isnan(read_raster(dir / "declared.tif")(1, 1)));
  EXPECT_EQ(read_raster(dir / "plain.tif")(1, 1), 0.0f);
}

// Int32 values next to the sentinel round to the same float32; only the sentinel is NaN.
TEST(RasterRead, WideTypeSentinelIsComparedExactly) {
  ScratchDir dir;
  const fs::path path = dir / "wide.tif";
  Image<std::int32_t> image(3, 1);
  image(0, 0) = std::numeric_limits<std::int32_t>::lowest();
  image(1, 0) = std::numeric_limits<std::int32_t>::lowest() + 1;
  image(2, 0) = 7;
  write_raster(path, image, {.nodata = double(std::numeric_limits<std::int32_t>::lowest())});
  const Image<float> values = read_raster(path);
  EXPECT_TRUE(std::isnan(values(0, 0)));
  EXPECT_FALSE(std::isnan(values(1, 0)));
  EXPECT_EQ(values(2, 0), 7.0f);
}

TEST(RasterRead, FloatSentinelOtherThanNaNBecomesNaN) {
  ScratchDir dir;
  const fs::path path = dir / "float.tif";
  Image<float> image(3, 2, 1, 1.5f);
  image(2, 1) = -9999.0f;
  write_raster(path, image, {.nodata = -9999.0});
  const Image<float> values = read_raster(path);
  EXPECT_TRUE(std::isnan(values(2, 1)));
  EXPECT_EQ(values(0, 0), 1.5f);
}

TEST(RasterRead, NativeTypeReadRefusesALossyConversion) {
  ScratchDir dir;
  const fs::path path = dir / "u16.tif";
  write_raster(path, Image<std::uint16_t>(4, 4, 1, 4000));
  const Error error = error_from([&] { read_raster_as<std::uint8_t>(path); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos);
  EXPECT_NE(std::string(error.what()).find("uint16"), std::string::npos) << error.what();
  // Widening is lossless and allowed.
  EXPECT_EQ(read_raster_as<std::int32_t>(path)(3, 3), 4000);
  EXPECT_EQ(read_raster_as<float>(path)(3, 3), 4000.0f);
}

TEST(RasterRead, MissingFileIsAnInputErrorNamingTheFile) {
  ScratchDir dir;
  const fs::path path = dir / "absent.tif";
  for (auto call :
       {+[](const fs::path& p) { read_raster(p); }, +[](const fs::path& p) { raster_info(p); }}) {
    const Error error = error_from([&] { call(path); });
    EXPECT_EQ(error.kind(), ErrorKind::Input);
    EXPECT_EQ(std::string(error.what()), path.string() + ": file not found");
  }
}

TEST(RasterRead, TextFileIsNotARaster) {
  ScratchDir dir;
  const fs::path path = dir / "notes.tif";
  test::write_text(path, "these are not pixels\n");
  const Error error = error_from([&] { read_raster(path); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  const std::string message = error.what();
  EXPECT_EQ(message.rfind(path.string() + ": not a raster GDAL can read", 0), 0u) << message;
}

TEST(RasterRead, BandOutOfRangeNamesTheBandAndTheCount) {
  ScratchDir dir;
  const fs::path path = dir / "three.tif";
  write_raster(path, position_pattern(5, 5, 3));
  for (int band : {0, 4}) {
    const Error error = error_from([&] { read_raster(path, {.bands = {1, band}}); });
    EXPECT_EQ(error.kind(), ErrorKind::Input);
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos);
    EXPECT_NE(message.find("band " + std::to_string(band) + " requested"), std::string::npos)
        << message;
    EXPECT_NE(message.find("3 bands"), std::string::npos) << message;
  }
}

TEST(RasterRead, WindowOutsideTheImageNamesWindowAndSize) {
  ScratchDir dir;
  const fs::path path = dir / "small.tif";
  write_raster(path, position_pattern(40, 30, 1));
  for (Window window : {Window{35, 27, 6, 3}, Window{-1, 0, 5, 5}, Window{0, 26, 5, 5},
                        Window{std::numeric_limits<int>::max(), 0, 5, 5}}) {
    const Error error = error_from([&] { read_raster(path, {.bands = {}, .window = window}); });
    EXPECT_EQ(error.kind(), ErrorKind::Input);
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos);
    EXPECT_NE(message.find("x=" + std::to_string(window.x)), std::string::npos) << message;
    EXPECT_NE(message.find("size 40x30"), std::string::npos) << message;
  }
}

TEST(RasterRead, EmptyWindowIsAUsageError) {
  ScratchDir dir;
  const fs::path path = dir / "small.tif";
  write_raster(path, position_pattern(40, 30, 1));
  for (Window window : {Window{0, 0, 0, 5}, Window{0, 0, 5, -2}}) {
    const Error error = error_from([&] { read_raster(path, {.bands = {}, .window = window}); });
    EXPECT_EQ(error.kind(), ErrorKind::Usage);
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos);
  }
}

// GDAL 3.6 stores int8 as Byte flagged SIGNEDBYTE; the float read must see -1, not 255.
TEST(RasterRead, SignedBytesAreReadAsNegativeValues) {
  ScratchDir dir;
  const fs::path path = dir / "int8.tif";
  Image<std::uint8_t> image(3, 1);
  image(0, 0) = 255;  // -1
  image(1, 0) = 128;  // -128
  image(2, 0) = 127;
  write_raster(path, image, {.creation_options = {"PIXELTYPE=SIGNEDBYTE"}});
  EXPECT_EQ(raster_info(path).bands[0].type, PixelType::Int8);
  const Image<float> values = read_raster(path);
  EXPECT_EQ(values(0, 0), -1.0f);
  EXPECT_EQ(values(1, 0), -128.0f);
  EXPECT_EQ(values(2, 0), 127.0f);
  EXPECT_EQ(error_from([&] { read_raster_as<std::uint8_t>(path); }).kind(), ErrorKind::Input);
}

TEST(RasterRead, ComplexBandsAreRefused) {
  ScratchDir dir;
  const fs::path path = dir / "complex.tif";
  GDALAllRegister();
  GDALDatasetH dataset =
      GDALCreate(GDALGetDriverByName("GTiff"), path.c_str(), 4, 4, 1, GDT_CFloat32, nullptr);
  ASSERT_NE(dataset, nullptr);
  GDALClose(dataset);
  EXPECT_EQ(raster_info(path).bands[0].type, PixelType::Complex);
  const Error error = error_from([&] { read_raster(path); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(error.what()).find("CFloat32"), std::string::npos) << error.what();
}

TEST(RasterRead, RealPleiadesImageByWindow) {
  DIASTEREO_REQUIRE_DATA(path, "pleiades_pair/img_01.tif");
  const RasterInfo info = raster_info(path, {"RPC"});
  EXPECT_EQ(info.width, 1024);
  EXPECT_EQ(info.height, 1024);
  ASSERT_EQ(info.band_count(), 1);
  EXPECT_EQ(info.bands[0].type, PixelType::UInt16);
  EXPECT_FALSE(info.metadata.at("RPC").at("LINE_NUM_COEFF").empty());

  const Window window{100, 200, 64, 32};
  const Image<std::uint16_t> raw =
      read_raster_as<std::uint16_t>(path, {.bands = {}, .window = window});
  const Image<float> values = read_raster(path, {.bands = {}, .window = window});
  ASSERT_EQ(values.width(), 64);
  ASSERT_EQ(values.height(), 32);
  ASSERT_EQ(values.bands(), 1);
  bool any_nonzero = false;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    EXPECT_EQ(values.values()[i], float(raw.values()[i]));
    any_nonzero |= raw.values()[i] != 0;
  }
  EXPECT_TRUE(any_nonzero);
}

}  // namespace
}  // namespace diastereo::io
