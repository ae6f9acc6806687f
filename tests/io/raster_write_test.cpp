// Writing: exact round trips per type, georeferencing, metadata (default domain, RPC tag, band
// descriptions) stored in the TIFF itself, creation options, COG, and the atomic-output rules.

#include <gdal.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::io {
namespace {
namespace fs = std::filesystem;
using test::ScratchDir;

using test::error_from;

std::vector<std::string> folder_entries(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Distinct values per pixel and band, plus the type's extremes, so a swapped band, shifted row
// or clamped conversion shows.
template <class T>
Image<T> typed_pattern(int width, int height, int bands) {
  Image<T> image(width, height, bands);
  for (int b = 0; b < bands; ++b)
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        image(x, y, b) = static_cast<T>((31 * y + 7 * x + 101 * b) % 200);
  image(0, 0, 0) = std::numeric_limits<T>::lowest();
  image(width - 1, height - 1, bands - 1) = std::numeric_limits<T>::max();
  return image;
}

template <class T>
PixelType pixel_type_for() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return PixelType::UInt8;
  if constexpr (std::is_same_v<T, std::uint16_t>) return PixelType::UInt16;
  if constexpr (std::is_same_v<T, std::int16_t>) return PixelType::Int16;
  if constexpr (std::is_same_v<T, std::uint32_t>) return PixelType::UInt32;
  if constexpr (std::is_same_v<T, std::int32_t>) return PixelType::Int32;
  if constexpr (std::is_same_v<T, float>) return PixelType::Float32;
  return PixelType::Float64;
}

struct GdalDataset {
  explicit GdalDataset(const fs::path& path) : handle(GDALOpen(path.c_str(), GA_ReadOnly)) {}
  ~GdalDataset() {
    if (handle) GDALClose(handle);
  }
  GDALDatasetH handle;
};

template <class T>
class RasterRoundTrip : public ::testing::Test {};
using PixelTypes = ::testing::Types<std::uint8_t, std::uint16_t, std::int16_t, std::uint32_t,
                                    std::int32_t, float, double>;
TYPED_TEST_SUITE(RasterRoundTrip, PixelTypes);

TYPED_TEST(RasterRoundTrip, ExactValuesForOneAndThreeBandsTiledAndStriped) {
  ScratchDir dir;
  for (int bands : {1, 3}) {
    for (auto [width, height] : {std::pair{300, 260}, std::pair{17, 9}}) {
      const fs::path path =
          dir / ("image_" + std::to_string(bands) + "_" + std::to_string(width) + ".tif");
      const Image<TypeParam> image = typed_pattern<TypeParam>(width, height, bands);
      write_raster(path, image);
      const Image<TypeParam> back = read_raster_as<TypeParam>(path);
      ASSERT_EQ(back.width(), width);
      ASSERT_EQ(back.height(), height);
      ASSERT_EQ(back.bands(), bands);
      EXPECT_EQ(back.values(), image.values()) << path;
      for (const BandInfo& band : raster_info(path).bands)
        EXPECT_EQ(band.type, pixel_type_for<TypeParam>());
    }
  }
}

TEST(RasterWrite, FloatNaNIsKeptAndDeclaredAsNodataOnEveryBand) {
  ScratchDir dir;
  const fs::path path = dir / "disp.tif";
  Image<float> image(6, 5, 2, 2.25f);
  image(3, 4, 1) = std::numeric_limits<float>::quiet_NaN();
  write_raster(path, image);
  const RasterInfo info = raster_info(path);
  for (const BandInfo& band : info.bands) {
    ASSERT_TRUE(band.nodata.has_value());
    EXPECT_TRUE(std::isnan(*band.nodata));
  }
  const Image<float> back = read_raster(path);
  EXPECT_TRUE(std::isnan(back(3, 4, 1)));
  EXPECT_EQ(back(3, 4, 0), 2.25f);
}

TEST(RasterWrite, IntegerImagesDeclareNoNodataUnlessAsked) {
  ScratchDir dir;
  write_raster(dir / "u8.tif", Image<std::uint8_t>(4, 4));
  EXPECT_FALSE(raster_info(dir / "u8.tif").bands[0].nodata.has_value());
  const Error error =
      error_from([&] { write_raster(dir / "bad.tif", Image<std::uint8_t>(4, 4), {.nodata = -1}); });
  EXPECT_EQ(error.kind(), ErrorKind::Usage);
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"u8.tif"});
}

TEST(RasterWrite, GeotransformAndEpsgRoundTrip) {
  ScratchDir dir;
  const fs::path path = dir / "dsm.tif";
  const std::array<double, 6> geotransform{512345.25, 0.5, 0.0, 4212345.75, 0.0, -0.5};
  write_raster(path, Image<float>(20, 10), {.geotransform = geotransform, .crs = "EPSG:32617"});
  const RasterInfo info = raster_info(path);
  ASSERT_TRUE(info.geotransform.has_value());
  EXPECT_EQ(*info.geotransform, geotransform);
  EXPECT_EQ(info.epsg, 32617);
  EXPECT_NE(info.crs_wkt.find("UTM zone 17N"), std::string::npos) << info.crs_wkt;

  // The WKT we report is accepted back as a CRS.
  write_raster(dir / "copy.tif", Image<float>(4, 4), {.crs = info.crs_wkt});
  EXPECT_EQ(raster_info(dir / "copy.tif").epsg, 32617);
}

// 20 RPC coefficients: `first`, then 0.001, 0.002, ...
std::string coefficients(double first) {
  std::ostringstream text;
  text << first;
  for (int i = 1; i < 20; ++i) text << ' ' << 1e-3 * i;
  return text.str();
}

std::map<std::string, std::string> complete_rpc() {
  return {{"LINE_OFF", "5000"},
          {"SAMP_OFF", "4000"},
          {"LAT_OFF", "43.25"},
          {"LONG_OFF", "-79.5"},
          {"HEIGHT_OFF", "150"},
          {"LINE_SCALE", "5001"},
          {"SAMP_SCALE", "4001"},
          {"LAT_SCALE", "0.05"},
          {"LONG_SCALE", "0.07"},
          {"HEIGHT_SCALE", "500"},
          {"LINE_NUM_COEFF", coefficients(0.5)},
          {"LINE_DEN_COEFF", coefficients(1.0)},
          {"SAMP_NUM_COEFF", coefficients(-0.25)},
          {"SAMP_DEN_COEFF", coefficients(1.0)}};
}

// Metadata must live in the TIFF: no side file, and a copy of the .tif alone still has it.
TEST(RasterWrite, MetadataRpcAndDescriptionsAreStoredInTheTiffItself) {
  ScratchDir dir;
  const fs::path path = dir / "rect.tif";
  WriteOptions options;
  options.metadata[""] = {{"DIASTEREO_KIND", "rectified"}, {"AREA_OR_POINT", "Area"}};
  options.metadata["RPC"] = complete_rpc();
  options.metadata["DIASTEREO"] = {{"PAIR", "left"}};
  options.metadata["xml:DIASTEREO"] = {{"", "<note>kept as one document</note>"}};
  options.band_descriptions = {"intensity"};
  write_raster(path, Image<std::uint16_t>(30, 20, 1, 9), options);
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"rect.tif"});

  ScratchDir elsewhere;
  const fs::path moved = elsewhere / "moved.tif";
  fs::copy_file(path, moved);
  const RasterInfo info = raster_info(moved, {"", "RPC", "DIASTEREO", "xml:DIASTEREO"});
  EXPECT_EQ(info.metadata.at("").at("DIASTEREO_KIND"), "rectified");
  EXPECT_EQ(info.metadata.at("DIASTEREO").at("PAIR"), "left");
  EXPECT_NE(info.metadata.at("xml:DIASTEREO").at("").find("<note>kept as one document</note>"),
            std::string::npos);
  for (const char* domain : {"", "RPC", "DIASTEREO", "xml:DIASTEREO"})
    EXPECT_NE(std::find(info.metadata_domains.begin(), info.metadata_domains.end(), domain),
              info.metadata_domains.end())
        << domain;
  EXPECT_EQ(info.bands[0].description, "intensity");

  GdalDataset dataset(moved);
  ASSERT_NE(dataset.handle, nullptr);
  const char* line_off = GDALGetMetadataItem(dataset.handle, "LINE_OFF", "RPC");
  const char* lat_scale = GDALGetMetadataItem(dataset.handle, "LAT_SCALE", "RPC");
  const char* samp_num = GDALGetMetadataItem(dataset.handle, "SAMP_NUM_COEFF", "RPC");
  ASSERT_TRUE(line_off && lat_scale && samp_num);
  EXPECT_EQ(std::stod(line_off), 5000.0);
  EXPECT_EQ(std::stod(lat_scale), 0.05);
  EXPECT_EQ(std::stod(samp_num), -0.25);
  EXPECT_EQ(std::stod(info.metadata.at("RPC").at("LONG_OFF")), -79.5);
}

TEST(RasterWrite, IncompleteRpcIsRefusedInsteadOfDropped) {
  ScratchDir dir;
  WriteOptions options;
  options.metadata["RPC"] = {{"LINE_OFF", "5000"}, {"SAMP_OFF", "4000"}};
  const Error error =
      error_from([&] { write_raster(dir / "rpc.tif", Image<float>(4, 4), options); });
  EXPECT_EQ(error.kind(), ErrorKind::Usage);
  EXPECT_NE(std::string(error.what()).find("RPC"), std::string::npos);
  EXPECT_TRUE(folder_entries(dir.path()).empty());
}

TEST(RasterWrite, DefaultsAreTiledDeflateWithPredictor) {
  ScratchDir dir;
  write_raster(dir / "big.tif", Image<float>(300, 260));
  write_raster(dir / "small.tif", Image<float>(40, 30));
  const RasterInfo big = raster_info(dir / "big.tif", {"IMAGE_STRUCTURE"});
  EXPECT_EQ(big.metadata.at("IMAGE_STRUCTURE").at("COMPRESSION"), "DEFLATE");
  EXPECT_EQ(big.metadata.at("IMAGE_STRUCTURE").at("PREDICTOR"), "3");

  int block_x = 0, block_y = 0;
  GdalDataset tiled(dir / "big.tif");
  GDALGetBlockSize(GDALGetRasterBand(tiled.handle, 1), &block_x, &block_y);
  EXPECT_EQ(block_x, 256);
  EXPECT_EQ(block_y, 256);
  GdalDataset striped(dir / "small.tif");
  GDALGetBlockSize(GDALGetRasterBand(striped.handle, 1), &block_x, &block_y);
  EXPECT_EQ(block_x, 40);  // strips span the width

  write_raster(dir / "u16.tif", Image<std::uint16_t>(10, 10));
  EXPECT_EQ(raster_info(dir / "u16.tif", {"IMAGE_STRUCTURE"})
                .metadata.at("IMAGE_STRUCTURE")
                .at("PREDICTOR"),
            "2");
}

TEST(RasterWrite, CreationOptionsOverrideDefaults) {
  ScratchDir dir;
  write_raster(dir / "zstd.tif", Image<float>(300, 260, 1, 3.0f),
               {.creation_options = {"COMPRESS=ZSTD", "blockxsize=512", "BLOCKYSIZE=128"}});
  const RasterInfo info = raster_info(dir / "zstd.tif", {"IMAGE_STRUCTURE"});
  EXPECT_EQ(info.metadata.at("IMAGE_STRUCTURE").at("COMPRESSION"), "ZSTD");
  int block_x = 0, block_y = 0;
  GdalDataset dataset(dir / "zstd.tif");
  GDALGetBlockSize(GDALGetRasterBand(dataset.handle, 1), &block_x, &block_y);
  EXPECT_EQ(block_x, 512);
  EXPECT_EQ(block_y, 128);

  // No codec: the default predictor is dropped rather than passed to GDAL to be ignored.
  write_raster(dir / "raw.tif", Image<float>(8, 8), {.creation_options = {"COMPRESS=NONE"}});
  const RasterInfo raw = raster_info(dir / "raw.tif", {"IMAGE_STRUCTURE"});
  EXPECT_FALSE(raw.metadata.at("IMAGE_STRUCTURE").count("COMPRESSION"));
  EXPECT_EQ(read_raster(dir / "raw.tif")(7, 7), 0.0f);
}

TEST(RasterWrite, InvalidCreationOptionsAreUsageErrors) {
  ScratchDir dir;
  for (const std::string option : {"COMPRESS=BOGUS", "NOT_AN_OPTION=1", "TILED"}) {
    const Error error = error_from(
        [&] { write_raster(dir / "x.tif", Image<float>(8, 8), {.creation_options = {option}}); });
    EXPECT_EQ(error.kind(), ErrorKind::Usage) << option;
    EXPECT_NE(std::string(error.what()).find((dir / "x.tif").string()), std::string::npos);
  }
  EXPECT_TRUE(folder_entries(dir.path()).empty());
}

TEST(RasterWrite, CogOutputIsACloudOptimizedGeoTiff) {
  ScratchDir dir;
  const fs::path path = dir / "dsm_cog.tif";
  Image<float> image(600, 520, 1);
  for (int y = 0; y < 520; ++y)
    for (int x = 0; x < 600; ++x) image(x, y) = 0.25f * x - y;
  WriteOptions options;
  options.geotransform = std::array<double, 6>{500000, 1, 0, 4000000, 0, -1};
  options.crs = "EPSG:32617";
  options.format = "COG";
  options.metadata[""] = {{"DIASTEREO_KIND", "dsm"}};
  options.metadata["RPC"] = complete_rpc();
  options.band_descriptions = {"height"};
  write_raster(path, image, options);

  const RasterInfo info = raster_info(path, {"IMAGE_STRUCTURE", "", "RPC"});
  EXPECT_EQ(info.metadata.at("IMAGE_STRUCTURE").at("LAYOUT"), "COG");
  EXPECT_EQ(info.metadata.at("IMAGE_STRUCTURE").at("COMPRESSION"), "DEFLATE");
  EXPECT_EQ(info.metadata.at("").at("DIASTEREO_KIND"), "dsm");
  EXPECT_EQ(std::stod(info.metadata.at("RPC").at("LINE_OFF")), 5000.0);
  EXPECT_EQ(info.bands[0].description, "height");
  EXPECT_TRUE(std::isnan(info.bands[0].nodata.value()));
  EXPECT_EQ(info.epsg, 32617);
  GdalDataset dataset(path);
  EXPECT_GT(GDALGetOverviewCount(GDALGetRasterBand(dataset.handle, 1)), 0);
  EXPECT_EQ(read_raster(path).values(), image.values());
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"dsm_cog.tif"});
}

TEST(RasterWrite, UnknownFormatIsAUsageError) {
  ScratchDir dir;
  const Error error =
      error_from([&] { write_raster(dir / "x.png", Image<float>(4, 4), {.format = "PNG"}); });
  EXPECT_EQ(error.kind(), ErrorKind::Usage);
}

TEST(RasterWrite, BadCrsAndDescriptionCountAreUsageErrors) {
  ScratchDir dir;
  const fs::path path = dir / "x.tif";
  Error error =
      error_from([&] { write_raster(path, Image<float>(4, 4), {.crs = "EPSG:nonsense"}); });
  EXPECT_EQ(error.kind(), ErrorKind::Usage);
  EXPECT_NE(std::string(error.what()).find("EPSG:nonsense"), std::string::npos);
  error = error_from(
      [&] { write_raster(path, Image<float>(4, 4, 2), {.band_descriptions = {"only one"}}); });
  EXPECT_EQ(error.kind(), ErrorKind::Usage);
  error = error_from([&] { write_raster(path, Image<float>()); });
  EXPECT_EQ(error.kind(), ErrorKind::Usage);
  EXPECT_TRUE(folder_entries(dir.path()).empty());
}

TEST(RasterWrite, NoTemporaryNameRemainsAfterSuccess) {
  ScratchDir dir;
  write_raster(dir / "out.tif", Image<float>(300, 260, 2));
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"out.tif"});
}

TEST(RasterWrite, ExistingTargetIsReplacedAndItsStaleSideFilesRemoved) {
  ScratchDir dir;
  const fs::path path = dir / "out.tif";
  write_raster(path, Image<std::uint8_t>(8, 8, 1, 1));
  // PAM metadata left from an older file would otherwise be read as the new file's.
  test::write_text(dir / "out.tif.aux.xml",
                   "<PAMDataset><Metadata><MDI key=\"STALE\">yes</MDI></Metadata></PAMDataset>");
  write_raster(path, Image<std::uint8_t>(5, 3, 1, 2));
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"out.tif"});
  const Image<std::uint8_t> back = read_raster_as<std::uint8_t>(path);
  EXPECT_EQ(back.width(), 5);
  EXPECT_EQ(back(4, 2), 2);
  EXPECT_FALSE(raster_info(path, {""}).metadata.at("").count("STALE"));
}

// A profile without GDAL's TIFF tags puts metadata in PAM: the side file follows the raster.
TEST(RasterWrite, SideFileUnderTheTemporaryNameMovesWithTheRaster) {
  ScratchDir dir;
  const fs::path path = dir / "baseline.tif";
  WriteOptions options;
  options.creation_options = {"PROFILE=BASELINE"};
  options.metadata[""] = {{"NOTE", "kept"}};
  write_raster(path, Image<float>(8, 8), options);
  for (const std::string& name : folder_entries(dir.path()))
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
  EXPECT_EQ(raster_info(path, {""}).metadata.at("").at("NOTE"), "kept");
}

TEST(RasterWrite, GdalFailureLeavesNoTemporaryAndKeepsTheOldFile) {
  ScratchDir dir;
  const fs::path path = dir / "out.tif";
  write_raster(path, Image<float>(300, 260, 1, 5.0f));
  // Valid as an option, refused by the TIFF writer: tile sizes must be multiples of 16.
  const Error error = error_from([&] {
    write_raster(path, Image<float>(300, 260), {.creation_options = {"BLOCKXSIZE=100"}});
  });
  EXPECT_EQ(error.kind(), ErrorKind::Runtime);
  EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos);
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"out.tif"});
  EXPECT_EQ(read_raster(path)(0, 0), 5.0f);
}

TEST(RasterWrite, UnwritableFolderIsAnErrorWithoutLeftovers) {
  // /proc exists as a folder but accepts no new files, even for root.
  const fs::path path = "/proc/diastereo-io-test.tif";
  const Error error = error_from([&] { write_raster(path, Image<float>(4, 4)); });
  EXPECT_EQ(error.kind(), ErrorKind::Runtime);
  EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos);
  EXPECT_FALSE(fs::exists(path));

  const Error missing_folder =
      error_from([] { write_raster("/nonexistent-folder/x.tif", Image<float>(4, 4)); });
  EXPECT_EQ(missing_folder.kind(), ErrorKind::Usage);
}

}  // namespace
}  // namespace diastereo::io
