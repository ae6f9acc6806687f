// The RPC readers on the real files of eight sensors, the agreement of our parsers with what
// GDAL reads from the same data, and the exact JSON round trip.

#include "diastereo/rpc/read.hpp"

#include <cpl_string.h>
#include <gdal.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/json.hpp"
#include "support/test_support.hpp"

namespace diastereo::rpc {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

constexpr std::array<double RpcModel::*, 10> kScalars{
    &RpcModel::row_offset, &RpcModel::col_offset, &RpcModel::lat_offset, &RpcModel::lon_offset,
    &RpcModel::alt_offset, &RpcModel::row_scale,  &RpcModel::col_scale,  &RpcModel::lat_scale,
    &RpcModel::lon_scale,  &RpcModel::alt_scale};
constexpr std::array<Polynomial RpcModel::*, 4> kPolynomials{
    &RpcModel::row_num, &RpcModel::row_den, &RpcModel::col_num, &RpcModel::col_den};
constexpr std::array<Polynomial InverseCoefficients::*, 4> kInversePolynomials{
    &InverseCoefficients::lon_num, &InverseCoefficients::lon_den, &InverseCoefficients::lat_num,
    &InverseCoefficients::lat_den};

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

void expect_same_polynomial(const Polynomial& a, const Polynomial& b, const std::string& what) {
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(bits(a[i]), bits(b[i])) << what << "[" << i << "]: " << a[i] << " vs " << b[i];
}

// Every number, bit for bit (operator== would let 0.0 equal -0.0).
void expect_same_numbers(const RpcModel& a, const RpcModel& b) {
  for (std::size_t i = 0; i < kScalars.size(); ++i)
    EXPECT_EQ(bits(a.*kScalars[i]), bits(b.*kScalars[i]))
        << "scalar #" << i << ": " << a.*kScalars[i] << " vs " << b.*kScalars[i];
  for (std::size_t i = 0; i < kPolynomials.size(); ++i)
    expect_same_polynomial(a.*kPolynomials[i], b.*kPolynomials[i], cat("polynomial #", i));
  ASSERT_EQ(a.inverse.has_value(), b.inverse.has_value());
  if (a.inverse)
    for (std::size_t i = 0; i < kInversePolynomials.size(); ++i)
      expect_same_polynomial((*a.inverse).*kInversePolynomials[i],
                             (*b.inverse).*kInversePolynomials[i], cat("inverse #", i));
}

void expect_identical(const RpcModel& a, const RpcModel& b) {
  expect_same_numbers(a, b);
  EXPECT_EQ(a.sensor, b.sensor);
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.image_size, b.image_size);
  EXPECT_TRUE(a == b);
}

// A small GeoTIFF made by GDAL, optionally carrying RPC metadata and creation options.
void write_tiff(const fs::path& path, int width, int height, const RpcModel* rpc = nullptr,
                const std::vector<std::string>& creation_options = {}) {
  GDALAllRegister();
  char** options = nullptr;
  for (const std::string& o : creation_options) options = CSLAddString(options, o.c_str());
  GDALDatasetH ds =
      GDALCreate(GDALGetDriverByName("GTiff"), path.c_str(), width, height, 1, GDT_Byte, options);
  CSLDestroy(options);
  ASSERT_NE(ds, nullptr) << "GDAL cannot create " << path;
  if (rpc) {
    char** md = nullptr;
    const char* scalar_keys[] = {"LINE_OFF",   "SAMP_OFF",    "LAT_OFF",    "LONG_OFF",
                                 "HEIGHT_OFF", "LINE_SCALE",  "SAMP_SCALE", "LAT_SCALE",
                                 "LONG_SCALE", "HEIGHT_SCALE"};
    const char* polynomial_keys[] = {"LINE_NUM_COEFF", "LINE_DEN_COEFF", "SAMP_NUM_COEFF",
                                     "SAMP_DEN_COEFF"};
    for (std::size_t i = 0; i < kScalars.size(); ++i)
      md = CSLSetNameValue(md, scalar_keys[i], cat((*rpc).*kScalars[i]).c_str());
    for (std::size_t i = 0; i < kPolynomials.size(); ++i) {
      std::string list;
      for (double c : (*rpc).*kPolynomials[i]) list += cat(c, " ");
      md = CSLSetNameValue(md, polynomial_keys[i], list.c_str());
    }
    GDALSetMetadata(ds, md, "RPC");
    CSLDestroy(md);
  }
  GDALClose(ds);
}

// ------------------------------------------------------------------ DigitalGlobe XML

TEST(RpcReadDigitalGlobe, WorldView2KnownValues) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/rpc_WV2.xml");
  const RpcModel m = read_digitalglobe_xml(path);
  EXPECT_EQ(m.format, format_name::kDigitalGlobeXml);
  EXPECT_EQ(m.sensor, "WV02");
  EXPECT_EQ(m.row_offset, 10108);  // no origin shift for DigitalGlobe
  EXPECT_EQ(m.col_offset, 14104);
  EXPECT_EQ(m.lat_offset, 45.6543);
  EXPECT_EQ(m.lon_offset, -0.3248);
  EXPECT_EQ(m.alt_offset, 97);
  EXPECT_EQ(m.row_scale, 10903);
  EXPECT_EQ(m.col_scale, 14264);
  EXPECT_EQ(m.lat_scale, 0.0457);
  EXPECT_EQ(m.lon_scale, 0.0636);
  EXPECT_EQ(m.alt_scale, 501);
  EXPECT_EQ(m.row_num[0], 1.594159e-03);
  EXPECT_EQ(m.row_num[19], -7.440788e-08);
  EXPECT_EQ(m.row_den[0], 1.0);
  EXPECT_EQ(m.col_num[0], 1.188955e-05);
  EXPECT_EQ(m.col_num[1], 9.908708000000001e-01);
  EXPECT_EQ(m.col_den[19], 0.0);
  EXPECT_FALSE(m.inverse);
  EXPECT_EQ(m.image_size, (std::array<int, 2>{28244, 20289}));
}

TEST(RpcReadDigitalGlobe, WorldView1And3) {
  DIASTEREO_REQUIRE_DATA(wv1, "rpc/rpc_WV1.xml");
  DIASTEREO_REQUIRE_DATA(wv3, "rpc/rpc_WV3.xml");
  const RpcModel m1 = read_digitalglobe_xml(wv1);
  EXPECT_EQ(m1.row_offset, 13413);
  EXPECT_EQ(m1.row_num[0], 6.460646e-03);
  EXPECT_EQ(m1.row_num[19], -2.620515e-08);
  EXPECT_EQ(m1.image_size, (std::array<int, 2>{35180, 26828}));
  const RpcModel m3 = read_digitalglobe_xml(wv3);
  EXPECT_EQ(m3.row_offset, 11984);
  EXPECT_EQ(m3.alt_scale, 500);
  EXPECT_EQ(m3.row_num[19], 8.064514999999999e-08);
  EXPECT_EQ(m3.image_size, (std::array<int, 2>{35180, 23969}));
  // rpcm's "WV3" sample says WV01 in its own SATID; the reader reports what the file says.
  EXPECT_EQ(m1.sensor, "WV01");
  EXPECT_EQ(m3.sensor, "WV01");
}

// ------------------------------------------------------------------ DIMAP XML

TEST(RpcReadDimap, PleiadesOffsetsBecomeZeroBased) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/rpc_PLEIADES.xml");
  const RpcModel m = read_dimap_xml(path);
  EXPECT_EQ(m.format, format_name::kDimapXml);
  EXPECT_EQ(m.sensor, "PHR");
  EXPECT_EQ(m.row_offset, 18087.5);  // LINE_OFF 18088.5 counted from 1
  EXPECT_EQ(m.col_offset, 19999.5);  // SAMP_OFF 20000.5
  EXPECT_EQ(m.row_scale, 18087.5);   // scales are lengths: unchanged
  EXPECT_EQ(m.col_scale, 19999.5);
  EXPECT_EQ(m.lat_offset, -34.8627648855538);
  EXPECT_EQ(m.lon_offset, -56.16987799334536);
  EXPECT_EQ(m.alt_offset, 70);
  EXPECT_EQ(m.lat_scale, 0.08714875721540594);
  EXPECT_EQ(m.lon_scale, 0.1143789948908491);
  EXPECT_EQ(m.alt_scale, 80);
  // Ground → image coefficients come from Inverse_Model ...
  EXPECT_EQ(m.row_num[0], 0.0006214298792708806);
  EXPECT_EQ(m.col_den[19], 6.757130088923075e-10);
  // ... and the image → ground ones from Direct_Model, SAMP_* giving longitude.
  ASSERT_TRUE(m.inverse);
  EXPECT_EQ(m.inverse->lon_num[0], 0.002345479145616565);
  EXPECT_EQ(m.inverse->lat_den[19], -5.242671540740914e-10);
  EXPECT_FALSE(m.image_size);
}

TEST(RpcReadDimap, Spot6IsoLatin1File) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/rpc_SPOT6.xml");
  const RpcModel m = read_dimap_xml(path);
  EXPECT_EQ(m.sensor, "SPOT6");
  EXPECT_EQ(m.row_offset, 12387.5);
  EXPECT_EQ(m.col_offset, 10975.5);
  EXPECT_EQ(m.lat_offset, 18.57519833);
  EXPECT_EQ(m.lon_offset, -72.26895693);
  EXPECT_EQ(m.row_num[0], 0.0003349535349312797);
  EXPECT_EQ(m.col_den[19], -6.235683135049497e-12);
  ASSERT_TRUE(m.inverse);
  EXPECT_EQ(m.inverse->lon_num[0], 0.006878777940272462);
  EXPECT_EQ(m.inverse->lat_den[19], 3.15724195878114e-14);
}

// Largest |project(inverse(p, h)) − p| over a grid covering the model's image and height range.
double worst_inverse_round_trip_px(const RpcModel& m) {
  double worst = 0;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (const double h : {m.min_altitude(), m.alt_offset, m.max_altitude()}) {
        const Point2 pixel{m.col_offset + m.col_scale * (0.2 * j - 1),
                           m.row_offset + m.row_scale * (0.2 * i - 1)};
        const Localization ground =
            localize(m, pixel, h, LocalizeOptions{.use_inverse_coefficients = true});
        worst = std::max(worst, distance(project(m, {ground.lon, ground.lat, h}), pixel));
      }
  return worst;
}

// Direct_Model and Inverse_Model are each other's inverse within the vendor's fit error
// (measured over the whole image and height range: 0.0020 px for PHR, 0.022 px for SPOT6).
// Giving SAMP_* to latitude instead misses by more than 100 px.
TEST(RpcReadDimap, InverseCoefficientsInvertTheProjection) {
  for (const char* name : {"rpc/rpc_PLEIADES.xml", "rpc/rpc_SPOT6.xml"}) {
    DIASTEREO_REQUIRE_DATA(path, name);
    SCOPED_TRACE(name);
    const RpcModel m = read_dimap_xml(path);
    EXPECT_LT(worst_inverse_round_trip_px(m), 0.05);

    RpcModel swapped_axes = m;
    std::swap(swapped_axes.inverse->lon_num, swapped_axes.inverse->lat_num);
    std::swap(swapped_axes.inverse->lon_den, swapped_axes.inverse->lat_den);
    EXPECT_GT(worst_inverse_round_trip_px(swapped_axes), 100);
  }
}

// Forward and inverse polynomials share the offsets, so this round trip cannot tell whether the
// one-pixel shift was applied: it measures the same with and without it. The shift itself is
// checked against GDAL below (and documented in read_xml.cpp).
TEST(RpcReadDimap, RoundTripIsBlindToTheOriginShift) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/rpc_PLEIADES.xml");
  const RpcModel shifted = read_dimap_xml(path);
  RpcModel unshifted = shifted;
  unshifted.row_offset += 1;
  unshifted.col_offset += 1;
  EXPECT_NEAR(worst_inverse_round_trip_px(shifted), worst_inverse_round_trip_px(unshifted), 1e-6);
}

// GDAL's DIMAP support (GDALMDReaderPleiades) also subtracts 1 from LINE_OFF and SAMP_OFF, both
// for an RPC_*.XML found beside an image and through the DIMAP driver: the two routes agree.
TEST(RpcReadDimap, GdalShiftsDimapOffsetsLikeWeDo) {
  DIASTEREO_REQUIRE_DATA(xml, "rpc/rpc_PLEIADES.xml");
  ScratchDir dir;
  const std::string id = "PHR1A_P_201301010000000_SEN_0000001-001";
  const fs::path image = dir / ("IMG_" + id + "_R1C1.TIF");
  write_tiff(image, 16, 12);
  fs::copy_file(xml, dir / ("RPC_" + id + ".XML"));
  const RpcModel ours = read_dimap_xml(xml);

  const RpcModel beside_image = read_rpc_from_raster(image);
  EXPECT_EQ(beside_image.row_offset, 18087.5);
  EXPECT_EQ(beside_image.col_offset, 19999.5);
  RpcModel comparable = ours;
  comparable.inverse.reset();  // GDAL exposes only the ground → image model
  expect_same_numbers(beside_image, comparable);

  test::write_text(dir / ("DIM_" + id + ".XML"), R"(<?xml version="1.0" encoding="UTF-8"?>
<Dimap_Document>
  <Metadata_Identification>
    <METADATA_FORMAT version="2.0">DIMAP</METADATA_FORMAT>
    <METADATA_PROFILE>PHR_SENSOR</METADATA_PROFILE>
    <METADATA_SUBPROFILE>PRODUCT</METADATA_SUBPROFILE>
  </Metadata_Identification>
  <Dataset_Sources><Source_Identification><Strip_Source>
    <MISSION>PHR</MISSION><MISSION_INDEX>1A</MISSION_INDEX>
  </Strip_Source></Source_Identification></Dataset_Sources>
  <Geoposition><Geoposition_Models><Rational_Function_Model><Component>
    <COMPONENT_TITLE>RPC Model</COMPONENT_TITLE>
    <COMPONENT_PATH href="RPC_)" + id + R"(.XML"/>
  </Component></Rational_Function_Model></Geoposition_Models></Geoposition>
  <Raster_Data>
    <Data_Access><Data_Files><Data_File tile_R="1" tile_C="1">
      <DATA_FILE_PATH href="IMG_)" + id + R"(_R1C1.TIF"/>
    </Data_File></Data_Files></Data_Access>
    <Raster_Dimensions><NROWS>12</NROWS><NCOLS>16</NCOLS><NBANDS>1</NBANDS></Raster_Dimensions>
  </Raster_Data>
</Dimap_Document>
)");
  const fs::path product = dir / ("DIM_" + id + ".XML");
  const RpcModel through_driver = read_rpc_from_raster(product);
  expect_same_numbers(through_driver, comparable);
  EXPECT_EQ(through_driver.image_size, (std::array<int, 2>{16, 12}));

  // Given the product file, our reader follows its Geoposition to the RPC file.
  const RpcModel from_product = read_rpc(product);
  EXPECT_EQ(from_product.sensor, "PHR1A");
  expect_same_numbers(from_product, ours);
}

// DIMAP v3 (Pléiades Neo) renames the models and counts pixels from 0 (GDAL issue #5716).
TEST(RpcReadDimap, PleiadesNeoLayoutKeepsOffsets) {
  DIASTEREO_REQUIRE_DATA(xml, "rpc/rpc_PLEIADES.xml");
  std::string text = test::read_text(xml);
  const auto replace = [&text](const std::string& from, const std::string& to) {
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at))
      text.replace(at, from.size(), to), at += to.size();
  };
  replace("PHR_SENSOR", "PNEO_SENSOR");
  replace("Inverse_Model>", "GroundtoImage_Values>");
  replace("Direct_Model>", "ImagetoGround_Values>");
  ScratchDir dir;
  test::write_text(dir / "RPC_PNEO.XML", text);
  const RpcModel neo = read_rpc(dir / "RPC_PNEO.XML");
  const RpcModel phr = read_dimap_xml(xml);
  EXPECT_EQ(neo.sensor, "PNEO");
  EXPECT_EQ(neo.row_offset, 18088.5);
  EXPECT_EQ(neo.col_offset, 20000.5);
  EXPECT_EQ(neo.row_num, phr.row_num);
  ASSERT_TRUE(neo.inverse);
  EXPECT_EQ(neo.inverse, phr.inverse);
}

// ------------------------------------------------------------------ ENMAP XML

constexpr const char* kEnmap =
    "rpc/ENMAP01-____L1B-DT0000001011_20220609T081225Z_001_V010111_20230119T143357Z-METADATA.XML";

TEST(RpcReadEnmap, FirstAndLastBand) {
  DIASTEREO_REQUIRE_DATA(path, kEnmap);
  const RpcModel first = read_rpc(path, ReadOptions{.model_index = 1});
  EXPECT_EQ(first.format, format_name::kEnmapXml);
  EXPECT_EQ(first.sensor, "EnMAP");
  EXPECT_EQ(first.row_offset, 512);
  EXPECT_EQ(first.col_offset, 500);
  EXPECT_EQ(first.lat_offset, 16.1388889204);
  EXPECT_EQ(first.row_num[0], -4.459781356966484e-03);
  EXPECT_EQ(first.col_den[19], 3.195580646910263e-07);
  EXPECT_EQ(first.image_size, (std::array<int, 2>{1000, 1024}));

  const RpcModel last = read_enmap_xml(path, 224);
  EXPECT_EQ(last.lat_offset, 16.1334920978);
  EXPECT_EQ(last.row_num[0], -4.459857073618545e-03);
  EXPECT_EQ(last.col_den[19], 2.131019220122704e-07);
  EXPECT_EQ(last.image_size, (std::array<int, 2>{1000, 1024}));
}

std::string usage_error_message(const std::function<void()>& call) {
  try {
    call();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Usage) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(RpcReadEnmap, BandMustBeChosenAndExist) {
  DIASTEREO_REQUIRE_DATA(path, kEnmap);
  const std::string none = usage_error_message([&] { read_rpc(path); });
  EXPECT_NE(none.find("224 RPC models (bands 1-224)"), std::string::npos) << none;
  EXPECT_NE(none.find(path.string()), std::string::npos) << none;
  for (int band : {0, 225}) {
    const std::string message =
        usage_error_message([&] { read_rpc(path, ReadOptions{.model_index = band}); });
    EXPECT_NE(message.find(cat("band ", band)), std::string::npos) << message;
    EXPECT_NE(message.find("1-224"), std::string::npos) << message;
  }
}

// ------------------------------------------------------------------ text, RPB, JSON, GeoTIFF

TEST(RpcReadText, IkonosUnitsAndErrBias) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/rpc_IKONOS.txt");
  const RpcModel m = read_rpc_text(path);
  EXPECT_EQ(m.format, format_name::kRpcText);
  EXPECT_EQ(m.row_offset, 5124);
  EXPECT_EQ(m.col_offset, 6334);
  EXPECT_EQ(m.lat_offset, -34.903);
  EXPECT_EQ(m.lon_offset, -56.1722);
  EXPECT_EQ(m.alt_offset, 28);
  EXPECT_EQ(m.lat_scale, 0.0661);
  EXPECT_EQ(m.alt_scale, 82);
  EXPECT_EQ(m.row_num[0], -1.490910093701323e-03);
  EXPECT_EQ(m.col_den[19], 1.929684859424581e-09);
  EXPECT_TRUE(m.sensor.empty());
}

TEST(RpcReadText, PlanetAndSkySat) {
  DIASTEREO_REQUIRE_DATA(l1a, "rpc/rpc_PLANET_L1A.txt");
  DIASTEREO_REQUIRE_DATA(l1b, "rpc/rpc_PLANET_L1B.txt");
  DIASTEREO_REQUIRE_DATA(skysat,
                         "rpc/20191015_073816_ssc1d3_0011_basic_l1a_panchromatic_dn_RPC.TXT");
  const RpcModel a = read_rpc_text(l1a);
  EXPECT_EQ(a.row_offset, 540.400296515938);
  EXPECT_EQ(a.lat_scale, -0.0234);  // a negative scale is valid: latitude grows downwards
  EXPECT_EQ(a.row_num[0], 4.1991252591374950);
  EXPECT_EQ(a.col_den[19], -5.877782791461196e-08);
  const RpcModel b = read_rpc_text(l1b);
  EXPECT_EQ(b.row_offset, 675);
  EXPECT_EQ(b.col_offset, 1600);
  const RpcModel s = read_rpc_text(skysat);
  EXPECT_EQ(s.row_offset, 539.48675);
  EXPECT_EQ(s.row_num[0], -0.0381273519881014);
  EXPECT_EQ(s.col_den[19], -5.04938965881774e-05);
}

TEST(RpcReadText, ByteOrderMarkAndWindowsLineEnds) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/rpc_PLANET_L1B.txt");
  std::string dos = "\xEF\xBB\xBF";
  for (const char c : test::read_text(path)) {
    if (c == '\n') dos += '\r';
    dos += c;
  }
  ScratchDir dir;
  test::write_text(dir / "dos_RPC.TXT", dos);
  expect_identical(read_rpc(dir / "dos_RPC.TXT"), read_rpc_text(path));
}

TEST(RpcReadJson, Dfc2019FileWithImageSize) {
  DIASTEREO_REQUIRE_DATA(path, "rpc/JAX_068_001_RGB.json");
  const RpcModel m = read_rpc_json(path);
  EXPECT_EQ(m.format, format_name::kRpcmJson);
  EXPECT_EQ(m.row_offset, 405.51806724276);
  EXPECT_EQ(m.alt_offset, -21);
  EXPECT_EQ(m.row_num[0], -0.00077350474);
  EXPECT_EQ(m.col_den[19], -4.048e-09);
  EXPECT_EQ(m.image_size, (std::array<int, 2>{746, 815}));
}

TEST(RpcReadGdal, PleiadesGeoTiffTags) {
  DIASTEREO_REQUIRE_DATA(img1, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(img2, "pleiades_pair/img_02.tif");
  const RpcModel m = read_rpc(img1);
  EXPECT_EQ(m.format, format_name::kGdalMetadata);
  EXPECT_EQ(m.image_size, (std::array<int, 2>{1024, 1024}));
  // The raw TIFF tag holds 19403.5 / 19999.5: GDAL's GeoTIFF reader adjusts nothing.
  EXPECT_EQ(m.row_offset, 19403.5);
  EXPECT_EQ(m.col_offset, 19999.5);
  EXPECT_EQ(m.lat_offset, -21.2316081288);
  EXPECT_EQ(m.row_num[0], -37.284870906);
  EXPECT_EQ(m.col_den[19], 5.17836239128e-09);
  EXPECT_EQ(read_rpc_from_raster(img2).image_size, (std::array<int, 2>{1031, 1102}));
}

// The 92 doubles of a classic TIFF's RPCCoefficientTag (50844), read without GDAL:
// ERR_BIAS, ERR_RAND, the 5 offsets and 5 scales (LINE, SAMP, LAT, LONG, HEIGHT), then
// LINE_NUM, LINE_DEN, SAMP_NUM, SAMP_DEN.
std::vector<double> raw_rpc_tag(const fs::path& tiff) {
  const std::string b = test::read_text(tiff);
  const bool little = b.substr(0, 2) == "II";
  const auto unsigned_at = [&](std::size_t at, int size) {
    std::uint64_t v = 0;
    for (int i = 0; i < size; ++i) {
      const auto byte = static_cast<unsigned char>(b.at(at + (little ? size - 1 - i : i)));
      v = (v << 8) | byte;
    }
    return v;
  };
  if (unsigned_at(2, 2) != 42) return {};  // BigTIFF is not needed here
  const std::size_t ifd = unsigned_at(4, 4);
  for (std::size_t i = 0; i < unsigned_at(ifd, 2); ++i) {
    const std::size_t entry = ifd + 2 + 12 * i;
    if (unsigned_at(entry, 2) != 50844 || unsigned_at(entry + 2, 2) != 12) continue;
    std::vector<double> values(unsigned_at(entry + 4, 4));
    const std::size_t data = unsigned_at(entry + 8, 4);
    for (std::size_t k = 0; k < values.size(); ++k)
      values[k] = std::bit_cast<double>(unsigned_at(data + 8 * k, 8));
    return values;
  }
  return {};
}

void expect_model_matches_tag(const RpcModel& m, const std::vector<double>& tag,
                              double relative_tolerance) {
  ASSERT_EQ(tag.size(), 92u);
  const std::array<double, 10> scalars{m.row_offset, m.col_offset, m.lat_offset, m.lon_offset,
                                       m.alt_offset, m.row_scale,  m.col_scale,  m.lat_scale,
                                       m.lon_scale,  m.alt_scale};
  for (std::size_t i = 0; i < scalars.size(); ++i)
    EXPECT_NEAR(scalars[i], tag[2 + i], relative_tolerance * std::abs(tag[2 + i])) << i;
  for (std::size_t p = 0; p < kPolynomials.size(); ++p)
    for (std::size_t i = 0; i < 20; ++i)
      EXPECT_NEAR((m.*kPolynomials[p])[i], tag[12 + 20 * p + i],
                  relative_tolerance * std::abs(tag[12 + 20 * p + i]))
          << p << "," << i;
}

// GDAL's GeoTIFF reader shifts nothing: the model equals the raw tag of the s2p Pléiades crop.
TEST(RpcReadGdal, GeoTiffTagsPassUnchanged) {
  DIASTEREO_REQUIRE_DATA(img1, "pleiades_pair/img_01.tif");
  expect_model_matches_tag(read_rpc_from_raster(img1), raw_rpc_tag(img1), 0.0);
}

// GDAL 3.6 prints tag doubles with %.15g, so values that need 16-17 digits come back rounded
// (1/6 becomes 0.166666666666667): within 5e-15 relative, 1e-10 px on a 20000 px scale.
TEST(RpcReadGdal, GeoTiffTagsThroughGdalKeepFifteenDigits) {
  RpcModel m;
  m.row_offset = 0.1 + 0.2;
  m.col_offset = 14103.999999999998;
  m.lat_offset = 45.654300000000006;
  m.lon_offset = -0.32480000000000003;
  m.alt_offset = 97;
  m.row_scale = 10903.000000000002;
  m.col_scale = 14264;
  m.lat_scale = 0.045700000000000005;
  m.lon_scale = 0.0636;
  m.alt_scale = 501;
  for (std::size_t i = 0; i < 20; ++i) {
    m.row_num[i] = 1.0 / (3.0 + static_cast<double>(i));
    m.col_num[i] = -1.0 / (7.0 + static_cast<double>(i));
  }
  m.row_den[0] = m.col_den[0] = 1;
  ScratchDir dir;
  write_tiff(dir / "tagged.tif", 8, 8, &m);
  const std::vector<double> tag = raw_rpc_tag(dir / "tagged.tif");
  ASSERT_FALSE(tag.empty()) << "GDAL wrote no RPC tag";
  expect_model_matches_tag(m, tag, 0.0);  // the tag itself holds the exact doubles
  expect_model_matches_tag(read_rpc_from_raster(dir / "tagged.tif"), tag, 5e-15);
}

// ------------------------------------------------------------------ detection

struct Sample {
  const char* file;
  const char* format;
  RpcModel (*reader)(const fs::path&);
};

RpcModel read_enmap_band_1(const fs::path& p) {
  return read_enmap_xml(p, 1);
}

const Sample kSamples[] = {
    {"rpc/JAX_068_001_RGB.json", format_name::kRpcmJson, read_rpc_json},
    {"rpc/rpc_IKONOS.txt", format_name::kRpcText, read_rpc_text},
    {"rpc/rpc_PLANET_L1A.txt", format_name::kRpcText, read_rpc_text},
    {"rpc/rpc_PLANET_L1B.txt", format_name::kRpcText, read_rpc_text},
    {"rpc/20191015_073816_ssc1d3_0011_basic_l1a_panchromatic_dn_RPC.TXT", format_name::kRpcText,
     read_rpc_text},
    {"rpc/rpc_WV1.xml", format_name::kDigitalGlobeXml, read_digitalglobe_xml},
    {"rpc/rpc_WV2.xml", format_name::kDigitalGlobeXml, read_digitalglobe_xml},
    {"rpc/rpc_WV3.xml", format_name::kDigitalGlobeXml, read_digitalglobe_xml},
    {"rpc/rpc_PLEIADES.xml", format_name::kDimapXml, read_dimap_xml},
    {"rpc/rpc_SPOT6.xml", format_name::kDimapXml, read_dimap_xml},
    {kEnmap, format_name::kEnmapXml, read_enmap_band_1},
    {"pleiades_pair/img_01.tif", format_name::kGdalMetadata, read_rpc_from_raster},
};

TEST(RpcReadDetect, PicksTheReaderOfEachFile) {
  for (const Sample& s : kSamples) {
    DIASTEREO_REQUIRE_DATA(path, s.file);
    SCOPED_TRACE(s.file);
    const RpcModel detected = read_rpc(path, ReadOptions{.model_index = 1});
    EXPECT_EQ(detected.format, s.format);
    expect_identical(detected, s.reader(path));
  }
}

// Content decides, not the name: a DigitalGlobe XML saved as .txt is still read as such.
TEST(RpcReadDetect, IgnoresTheExtension) {
  DIASTEREO_REQUIRE_DATA(wv2, "rpc/rpc_WV2.xml");
  DIASTEREO_REQUIRE_DATA(ikonos, "rpc/rpc_IKONOS.txt");
  ScratchDir dir;
  fs::copy_file(wv2, dir / "camera.txt");
  fs::copy_file(ikonos, dir / "camera.xml");
  EXPECT_EQ(read_rpc(dir / "camera.txt").format, format_name::kDigitalGlobeXml);
  EXPECT_EQ(read_rpc(dir / "camera.xml").format, format_name::kRpcText);
}

// GDAL reading an _RPC.TXT beside an image and our standalone parse of the same file agree on
// every number, units and leading '+' signs included.
TEST(RpcReadGdal, SidecarTextAgreesWithStandaloneParse) {
  for (const char* name : {"rpc/rpc_IKONOS.txt", "rpc/rpc_PLANET_L1A.txt",
                           "rpc/20191015_073816_ssc1d3_0011_basic_l1a_panchromatic_dn_RPC.TXT"}) {
    DIASTEREO_REQUIRE_DATA(text, name);
    SCOPED_TRACE(name);
    ScratchDir dir;
    write_tiff(dir / "scene.tif", 20, 10);
    fs::copy_file(text, dir / "scene_RPC.TXT");
    const RpcModel through_gdal = read_rpc(dir / "scene.tif");
    EXPECT_EQ(through_gdal.format, format_name::kGdalMetadata);
    EXPECT_EQ(through_gdal.image_size, (std::array<int, 2>{20, 10}));
    expect_same_numbers(through_gdal, read_rpc_text(dir / "scene_RPC.TXT"));
  }
}

// An .RPB written by GDAL itself reads back, standalone and through GDAL, to the model it was
// written from, bit for bit (17 significant digits go in, GDAL copies the strings).
TEST(RpcReadGdal, GdalWrittenRpbReadsBackExactly) {
  DIASTEREO_REQUIRE_DATA(wv2, "rpc/rpc_WV2.xml");
  const RpcModel original = read_digitalglobe_xml(wv2);
  ScratchDir dir;
  write_tiff(dir / "scene.tif", 30, 20, &original, {"RPB=YES"});
  ASSERT_TRUE(fs::exists(dir / "scene.RPB"));
  const RpcModel standalone = read_rpc(dir / "scene.RPB");
  EXPECT_EQ(standalone.format, format_name::kRpb);
  expect_same_numbers(standalone, read_rpb(dir / "scene.RPB"));
  RpcModel numbers_only = original;
  numbers_only.image_size.reset();
  expect_same_numbers(standalone, numbers_only);
  expect_same_numbers(read_rpc_from_raster(dir / "scene.tif"), numbers_only);
}

TEST(RpcReadGdal, MetadataMapDirectly) {
  const std::string coefficients = "1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0.5";
  const std::map<std::string, std::string> md{{"LINE_OFF", "10"},
                                              {"SAMP_OFF", "+20.5 pixels"},
                                              {"LAT_OFF", "45"},
                                              {"LONG_OFF", "-3 degrees"},
                                              {"HEIGHT_OFF", "100"},
                                              {"LINE_SCALE", "10"},
                                              {"SAMP_SCALE", "20"},
                                              {"LAT_SCALE", "-0.01"},
                                              {"LONG_SCALE", "0.01"},
                                              {"HEIGHT_SCALE", "500 m"},
                                              {"LINE_NUM_COEFF", coefficients},
                                              {"LINE_DEN_COEFF", coefficients},
                                              {"SAMP_NUM_COEFF", coefficients},
                                              {"SAMP_DEN_COEFF", coefficients},
                                              {"ERR_BIAS", "-1"}};
  const RpcModel m = rpc_from_metadata(md, "test metadata");
  EXPECT_EQ(m.col_offset, 20.5);
  EXPECT_EQ(m.lon_offset, -3);
  EXPECT_EQ(m.alt_scale, 500);
  EXPECT_EQ(m.col_den[19], 0.5);
  EXPECT_EQ(m.format, format_name::kGdalMetadata);
}

// ------------------------------------------------------------------ JSON round trip

TEST(RpcJson, RoundTripIsExactForEverySensor) {
  for (const Sample& s : kSamples) {
    DIASTEREO_REQUIRE_DATA(path, s.file);
    SCOPED_TRACE(s.file);
    const RpcModel original = read_rpc(path, ReadOptions{.model_index = 1});
    const std::string text = to_json(original).dump(2);
    const RpcModel back = rpc_from_json(nlohmann::json::parse(text), "round trip");
    expect_identical(back, original);

    ScratchDir dir;
    test::write_text(dir / "model.json", text);
    expect_identical(read_rpc(dir / "model.json"), original);
  }
}

TEST(RpcJson, RoundTripKeepsAwkwardDoubles) {
  RpcModel m;
  m.row_offset = 0.1 + 0.2;  // needs all 17 digits
  m.col_offset = -0.0;
  m.lat_offset = 5e-324;  // the smallest subnormal
  m.lon_offset = 1.7976931348623157e308;
  m.alt_scale = 1.0 / 3.0;
  m.row_den[0] = m.col_den[0] = 1;
  m.row_num[7] = std::nextafter(1.0, 2.0);
  m.inverse = InverseCoefficients{};
  m.inverse->lon_den[0] = m.inverse->lat_den[0] = 1;
  m.inverse->lat_num[19] = -2.2250738585072014e-308;
  m.sensor = "TEST";
  m.format = "";
  m.image_size = std::array<int, 2>{7, 9};
  expect_identical(rpc_from_json(nlohmann::json::parse(to_json(m).dump()), "awkward"), m);
}

TEST(RpcJson, SidecarShape) {
  RpcModel m;
  m.row_den[0] = m.col_den[0] = 1;
  const nlohmann::json j = to_json(m);
  EXPECT_EQ(j["schema"], "diastereo.rpc");
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["rpc"]["row_num"].size(), 20u);
  EXPECT_FALSE(j["rpc"].contains("lon_num"));
  EXPECT_FALSE(j.contains("image_size"));
  // A sidecar without source_format reads as our own JSON format.
  nlohmann::json bare = j;
  bare.erase("source_format");
  EXPECT_EQ(rpc_from_json(bare, "sidecar").format, format_name::kDiastereoJson);
}

}  // namespace
}  // namespace diastereo::rpc
