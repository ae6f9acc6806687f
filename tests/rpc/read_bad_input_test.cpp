// Corrupt, truncated and foreign files given to read_rpc: each must be an Input error whose one
// line names the file and the field at fault, never a crash, a silent default or a wrong model.

#include <gdal.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::rpc {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

// read_rpc must throw Error(Input) whose message names `path` and contains every `expected`.
void expect_input_error(const fs::path& path, std::initializer_list<std::string> expected,
                        const ReadOptions& options = {}) {
  try {
    const RpcModel m = read_rpc(path, options);
    ADD_FAILURE() << path << " was accepted (format " << m.format << ")";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.kind(), ErrorKind::Input) << message;
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    for (const std::string& part : expected)
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
  }
}

std::string twenty(const std::string& first = "1") {
  std::string list = first;
  for (int i = 1; i < 20; ++i) list += " 0";
  return list;
}

// A valid "KEY: value" RPC file, with some values replaced or keys removed.
std::string rpc_text(const std::map<std::string, std::string>& replace = {}) {
  std::vector<std::pair<std::string, std::string>> lines{{"LINE_OFF", "500"},
                                                         {"SAMP_OFF", "600"},
                                                         {"LAT_OFF", "45.5"},
                                                         {"LONG_OFF", "6.25"},
                                                         {"HEIGHT_OFF", "300"},
                                                         {"LINE_SCALE", "500"},
                                                         {"SAMP_SCALE", "600"},
                                                         {"LAT_SCALE", "0.05"},
                                                         {"LONG_SCALE", "0.07"},
                                                         {"HEIGHT_SCALE", "500"},
                                                         {"LINE_NUM_COEFF", twenty("0.1")},
                                                         {"LINE_DEN_COEFF", twenty()},
                                                         {"SAMP_NUM_COEFF", twenty("-0.2")},
                                                         {"SAMP_DEN_COEFF", twenty()}};
  std::string text;
  for (auto& [key, value] : lines) {
    const auto it = replace.find(key);
    if (it != replace.end() && it->second == "<drop>") continue;
    text += key + ": " + (it != replace.end() ? it->second : value) + "\n";
  }
  return text;
}

struct BadInput : ::testing::Test {
  ScratchDir dir;
  fs::path write(const std::string& name, const std::string& content) {
    const fs::path p = dir / name;
    test::write_text(p, content);
    return p;
  }
};

TEST_F(BadInput, TheValidBaseFileIsAccepted) {
  const RpcModel m = read_rpc(write("ok_RPC.TXT", rpc_text()));
  EXPECT_EQ(m.row_offset, 500);
  EXPECT_EQ(m.col_num[0], -0.2);
}

TEST_F(BadInput, GarbledNumber) {
  expect_input_error(write("a_RPC.TXT", rpc_text({{"LINE_OFF", "12a4"}})),
                     {"LINE_OFF", "12a4", "not a number"});
  expect_input_error(write("b_RPC.TXT", rpc_text({{"LAT_OFF", "45.5.1"}})), {"LAT_OFF"});
  expect_input_error(write("c_RPC.TXT", rpc_text({{"LINE_DEN_COEFF", twenty("1x")}})),
                     {"LINE_DEN_COEFF[1]", "1x"});
  // A second number where a unit may stand.
  expect_input_error(write("d_RPC.TXT", rpc_text({{"SAMP_OFF", "12 4"}})), {"SAMP_OFF", "unit"});
}

TEST_F(BadInput, WrongCoefficientCount) {
  std::string nineteen = twenty();
  nineteen.resize(nineteen.rfind(' '));
  expect_input_error(write("a_RPC.TXT", rpc_text({{"LINE_NUM_COEFF", nineteen}})),
                     {"LINE_NUM_COEFF", "19 coefficients", "expected 20"});
  expect_input_error(write("b_RPC.TXT", rpc_text({{"SAMP_DEN_COEFF", twenty() + " 0"}})),
                     {"SAMP_DEN_COEFF", "21 coefficients"});
  // The one-per-line layout with its last line missing.
  std::string numbered;
  for (int i = 1; i <= 19; ++i) numbered += "LINE_NUM_COEFF_" + std::to_string(i) + ": 0\n";
  expect_input_error(write("c_RPC.TXT", rpc_text({{"LINE_NUM_COEFF", "<drop>"}}) + numbered),
                     {"LINE_NUM_COEFF_20 is missing"});
}

TEST_F(BadInput, ZeroScale) {
  expect_input_error(write("a_RPC.TXT", rpc_text({{"LINE_SCALE", "0"}})), {"LINE_SCALE", "zero"});
  expect_input_error(write("b_RPC.TXT", rpc_text({{"HEIGHT_SCALE", "-0.0"}})),
                     {"HEIGHT_SCALE", "zero"});
}

TEST_F(BadInput, NonFiniteNumbers) {
  for (const char* value : {"nan", "NaN", "inf", "-inf", "infinity", "1e999"}) {
    SCOPED_TRACE(value);
    expect_input_error(write("a_RPC.TXT", rpc_text({{"LAT_OFF", value}})), {"LAT_OFF", value});
  }
  expect_input_error(write("b_RPC.TXT", rpc_text({{"LINE_NUM_COEFF", twenty("nan")}})),
                     {"LINE_NUM_COEFF[1]", "not a finite number"});
}

TEST_F(BadInput, AllZeroDenominator) {
  expect_input_error(write("a_RPC.TXT", rpc_text({{"LINE_DEN_COEFF", twenty("0")}})),
                     {"LINE_DEN_COEFF", "all zeros"});
}

TEST_F(BadInput, MissingAndRepeatedFields) {
  expect_input_error(write("a_RPC.TXT", rpc_text({{"HEIGHT_OFF", "<drop>"}})),
                     {"HEIGHT_OFF is missing"});
  expect_input_error(write("b_RPC.TXT", rpc_text() + "LINE_OFF: 7\n"),
                     {"LINE_OFF appears twice", "lines 1 and 15"});
  expect_input_error(write("c_RPC.TXT", rpc_text() + "this line has no colon\n"),
                     {"c_RPC.TXT:15", "KEY: value"});
}

TEST_F(BadInput, EmptyFile) {
  expect_input_error(write("empty.txt", ""), {"empty", "Supported formats"});
  expect_input_error(write("blank.txt", " \n\t\n"), {"empty"});
}

TEST_F(BadInput, BinaryFile) {
  std::mt19937 random(20240611);
  std::string bytes(4096, '\0');
  for (char& b : bytes) b = static_cast<char>(random() & 0xFF);
  expect_input_error(write("noise.bin", bytes),
                     {"unsupported RPC format", "binary", "DigitalGlobe XML"});
  // Short noise without a NUL byte still counts as binary.
  std::string short_noise;
  for (int i = 0; i < 64; ++i) short_noise += static_cast<char>(1 + random() % 255);
  expect_input_error(write("short.bin", short_noise), {"unsupported RPC format"});
}

TEST_F(BadInput, MissingFileAndFolder) {
  expect_input_error(dir / "does_not_exist.xml", {"file not found"});
  fs::create_directory(dir / "folder");
  expect_input_error(dir / "folder", {"folder"});
}

TEST_F(BadInput, UnsupportedXml) {
  expect_input_error(write("other.xml", "<?xml version=\"1.0\"?>\n<!-- c -->\n<Foo><Bar/></Foo>\n"),
                     {"unsupported RPC format", "<Foo>", "Supported formats", "DIMAP XML"});
  expect_input_error(write("broken.xml", "<isd><RPB><IMAGE></RPB>"), {"invalid XML"});
}

// rpcm's sample: a VRT with an RPC metadata domain. GDAL would read RPCs from it, but they
// describe the derived VRT image, not a camera file, so read_rpc refuses it by name.
TEST_F(BadInput, VrtIsRefusedByName) {
  DIASTEREO_REQUIRE_DATA(vrt, "rpc/rpc_unsupported.xml");
  expect_input_error(vrt, {"unsupported RPC format", "<VRTDataset>", "Supported formats"});
}

TEST_F(BadInput, ImageWithoutRpc) {
  GDALAllRegister();
  const fs::path image = dir / "plain.tif";
  GDALDatasetH ds =
      GDALCreate(GDALGetDriverByName("GTiff"), image.c_str(), 4, 4, 1, GDT_Byte, nullptr);
  ASSERT_NE(ds, nullptr);
  GDALClose(ds);
  expect_input_error(image, {"GTiff", "no RPC metadata", ".RPB"});
}

TEST_F(BadInput, UnknownText) {
  expect_input_error(write("notes.txt", "some notes\nabout a camera\n"),
                     {"unsupported RPC format", "'KEY: value' RPC text"});
}

const std::string kUnitPolynomial = "[1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]";

std::string rpc_object(const std::string& row_num = kUnitPolynomial, bool with_col_scale = true) {
  const std::string& ones = kUnitPolynomial;
  return std::string("{\"row_offset\": 1, \"col_offset\": 2, \"lat_offset\": 3, ") +
         "\"lon_offset\": 4, \"alt_offset\": 5, \"row_scale\": 6, " +
         (with_col_scale ? "\"col_scale\": 7, " : "") +
         "\"lat_scale\": 8, \"lon_scale\": 9, \"alt_scale\": 10, \"row_num\": " + row_num +
         ", \"row_den\": " + ones + ", \"col_num\": " + ones + ", \"col_den\": " + ones + "}";
}

TEST_F(BadInput, JsonFields) {
  EXPECT_EQ(read_rpc(write("ok.json", "{\"rpc\": " + rpc_object() + "}")).col_scale, 7);
  expect_input_error(write("a.json", "{\"rpc\": " + rpc_object("[1,0]", false) + "}"),
                     {"rpc.col_scale is missing"});
  expect_input_error(
      write("b.json",
            "{\"rpc\": " + rpc_object("[1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]") + "}"),
      {"rpc.row_num", "21 coefficients", "expected 20"});
  expect_input_error(write("c.json", "{\"rpc\": " +
                                         rpc_object("[1,0,0,0,0,0,0,0,0,0,0,0,0,0,"
                                                    "0,0,0,0,0,\"x\"]") +
                                         "}"),
                     {"rpc.row_num[19]", "expected a number"});
  expect_input_error(write("d.json", rpc_object().substr(0, 40)), {"invalid JSON"});
  expect_input_error(
      write("e.json", "{\"rpc\": " + rpc_object() + ", \"width\": -3, \"height\": 5}"),
      {"width", "positive integer"});
  expect_input_error(write("f.json", "{\"width\": 3}"), {"row_offset is missing"});
  expect_input_error(write("g.json", "[1, 2]"), {"JSON document is array", "expected an object"});
}

TEST_F(BadInput, JsonSchemaMustBeOurs) {
  const std::string rpc = rpc_object();
  EXPECT_EQ(read_rpc(write("ok.json",
                           "{\"schema\": \"diastereo.rpc\", \"schema_version\": 1, "
                           "\"rpc\": " +
                               rpc + "}"))
                .format,
            format_name::kDiastereoJson);
  expect_input_error(
      write("a.json",
            "{\"schema\": \"diastereo.dsm\", \"schema_version\": 1, \"rpc\": " + rpc + "}"),
      {"schema", "diastereo.dsm", "diastereo.rpc"});
  expect_input_error(
      write("b.json",
            "{\"schema\": \"diastereo.rpc\", \"schema_version\": 2, \"rpc\": " + rpc + "}"),
      {"schema_version", "2", "reads version 1"});
}

std::string digitalglobe_xml(const std::string& line_num) {
  std::string x = "<?xml version=\"1.0\"?>\n<isd><RPB><SATID>WV02</SATID><IMAGE>";
  for (const char* k : {"LINEOFFSET", "SAMPOFFSET", "LATOFFSET", "LONGOFFSET", "HEIGHTOFFSET",
                        "LINESCALE", "SAMPSCALE", "LATSCALE", "LONGSCALE", "HEIGHTSCALE"})
    x += std::string("<") + k + ">1.5</" + k + ">";
  x += "<LINENUMCOEFList><LINENUMCOEF>" + line_num + "</LINENUMCOEF></LINENUMCOEFList>";
  for (const char* k : {"LINEDENCOEF", "SAMPNUMCOEF", "SAMPDENCOEF"})
    x += std::string("<") + k + "List><" + k + ">" + twenty() + "</" + k + "></" + k + "List>";
  return x + "</IMAGE></RPB></isd>\n";
}

TEST_F(BadInput, DigitalGlobeXml) {
  EXPECT_EQ(read_rpc(write("ok.xml", digitalglobe_xml(twenty()))).sensor, "WV02");
  std::string nineteen = twenty();
  nineteen.resize(nineteen.rfind(' '));
  expect_input_error(write("a.xml", digitalglobe_xml(nineteen)),
                     {"isd.RPB.IMAGE.LINENUMCOEFList.LINENUMCOEF", "19 coefficients"});
  std::string no_offset = digitalglobe_xml(twenty());
  no_offset.erase(no_offset.find("<SAMPOFFSET>"),
                  std::string("<SAMPOFFSET>1.5</SAMPOFFSET>").size());
  expect_input_error(write("b.xml", no_offset), {"isd.RPB.IMAGE.SAMPOFFSET is missing"});
  expect_input_error(write("c.xml", "<isd><IMD/></isd>"), {"isd.RPB.IMAGE is missing"});
}

TEST_F(BadInput, DimapXml) {
  DIASTEREO_REQUIRE_DATA(xml, "rpc/rpc_PLEIADES.xml");
  std::string text = test::read_text(xml);
  const std::string line_off = "<LINE_OFF>18088.5</LINE_OFF>";
  std::string garbled = text;
  garbled.replace(garbled.find(line_off), line_off.size(), "<LINE_OFF>18O88.5</LINE_OFF>");
  expect_input_error(write("a.xml", garbled), {"RFM_Validity.LINE_OFF", "18O88.5"});
  std::string missing = text;
  missing.erase(missing.find(line_off), line_off.size());
  expect_input_error(write("b.xml", missing), {"RFM_Validity.LINE_OFF is missing"});
  const std::string coeff = "<SAMP_NUM_COEFF_7>";
  std::string no_coefficient = text;
  no_coefficient.erase(no_coefficient.find(coeff), no_coefficient.find("</SAMP_NUM_COEFF_7>") + 19 -
                                                       no_coefficient.find(coeff));
  expect_input_error(write("c.xml", no_coefficient), {"SAMP_NUM_COEFF_7 is missing"});
  expect_input_error(write("d.xml", "<Dimap_Document><Metadata_Identification/></Dimap_Document>"),
                     {"Global_RFM", "RPC_*.XML"});
}

TEST_F(BadInput, Rpb) {
  const std::string base =
      "satId = \"WV02\";\nBEGIN_GROUP = IMAGE\n\tlineOffset = 10;\n\tsampOffset = 20;\n"
      "\tlatOffset = 45;\n\tlongOffset = 6;\n\theightOffset = 100;\n\tlineScale = 10;\n"
      "\tsampScale = 20;\n\tlatScale = 0.1;\n\tlongScale = 0.1;\n\theightScale = 500;\n";
  const auto list = [](int n) {
    std::string l = "(\n\t\t\t1";
    for (int i = 1; i < n; ++i) l += ",\n\t\t\t0";
    return l + ")";
  };
  const std::string tail = "\tlineDenCoef = " + list(20) + ";\n\tsampNumCoef = " + list(20) +
                           ";\n\tsampDenCoef = " + list(20) + ";\nEND_GROUP = IMAGE\nEND;\n";
  const RpcModel ok =
      read_rpc(write("ok.RPB", base + "\tlineNumCoef = " + list(20) + ";\n" + tail));
  EXPECT_EQ(ok.format, format_name::kRpb);
  EXPECT_EQ(ok.sensor, "WV02");
  expect_input_error(write("a.RPB", base + "\tlineNumCoef = " + list(19) + ";\n" + tail),
                     {"lineNumCoef", "19 coefficients"});
  expect_input_error(write("b.RPB", base + "\tlineNumCoef = (1, 2;\n" + tail), {"missing closing"});
}

// Asking for a model the file does not have is the caller's mistake, not the file's.
TEST_F(BadInput, ModelIndexOnSingleModelFile) {
  const fs::path path = write("a_RPC.TXT", rpc_text());
  EXPECT_NO_THROW(read_rpc(path, ReadOptions{.model_index = 1}));
  try {
    read_rpc(path, ReadOptions{.model_index = 3});
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Usage);
    EXPECT_NE(std::string(e.what()).find("model index 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace diastereo::rpc
