// rpc-info run as a user runs it: output, exit codes, one-line errors.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

std::string shell_quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

int line_count(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// A user error gives exactly one line on stderr starting with "error:" and naming `what`.
void expect_one_line_error(const CommandResult& r, int code, const std::string& what) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << "expected '" << what << "' in: " << r.err;
}

TEST(RpcInfoCli, VersionNamesToolAndDependencies) {
  const CommandResult r = run_tool("rpc-info", "--version");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* part : {"rpc-info", "git", "GDAL", "PROJ", "OpenCV", "LibTorch"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << " missing in: " << r.out;
}

TEST(RpcInfoCli, HelpHasDescriptionAndExample) {
  const CommandResult r = run_tool("rpc-info", "--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Example:"), std::string::npos);
  EXPECT_NE(r.out.find("--localize"), std::string::npos);
}

TEST(RpcInfoCli, UsageErrorsExitTwo) {
  expect_one_line_error(run_tool("rpc-info", ""), 2, "IMAGE_OR_RPC_FILE");
  expect_one_line_error(run_tool("rpc-info", "x.tif --no-such-option"), 2, "--no-such-option");
  expect_one_line_error(run_tool("rpc-info", "x.tif --project 1 2"), 2, "--project");
  expect_one_line_error(run_tool("rpc-info", "x.tif --threads -3"), 2, "--threads");
}

TEST(RpcInfoCli, SummaryOfThePleiadesImage) {
  DIASTEREO_REQUIRE_DATA(image, "pleiades_pair/img_01.tif");
  const CommandResult r = run_tool("rpc-info", shell_quoted(image) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["image_size"], nlohmann::json({1024, 1024}));
  EXPECT_TRUE(j["rpc"]["row_offset"].is_number()) << j.dump();
  EXPECT_EQ(j["rpc"]["col_num"].size(), 20u);
  // The text summary prints the same numbers.
  const CommandResult text = run_tool("rpc-info", shell_quoted(image));
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_EQ(text.out.find("null"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("Offsets:     row "), std::string::npos) << text.out;
  // Pléiades 1B panchromatic: 0.7 m at nadir, resampled to 0.5 m products; a crop keeps that.
  const double gsd = j["gsd_m"]["along_x"].get<double>();
  EXPECT_GT(gsd, 0.4);
  EXPECT_LT(gsd, 0.9);
}

TEST(RpcInfoCli, ProjectAndLocalizeAreInverse) {
  DIASTEREO_REQUIRE_DATA(image, "pleiades_pair/img_01.tif");
  const CommandResult loc =
      run_tool("rpc-info", shell_quoted(image) + " --localize 100.25 700.5 120 --json");
  ASSERT_EQ(loc.exit_code, 0) << loc.err;
  const auto g = nlohmann::json::parse(loc.out)["localization"];
  ASSERT_TRUE(g["converged"].get<bool>());
  char args[256];
  std::snprintf(args, sizeof args, " --project %.15f %.15f 120 --json", g["lon"].get<double>(),
                g["lat"].get<double>());
  const CommandResult proj = run_tool("rpc-info", shell_quoted(image) + args);
  ASSERT_EQ(proj.exit_code, 0) << proj.err;
  const auto p = nlohmann::json::parse(proj.out)["projection"];
  EXPECT_NEAR(p["x"].get<double>(), 100.25, 1e-6);
  EXPECT_NEAR(p["y"].get<double>(), 700.5, 1e-6);
}

TEST(RpcInfoCli, FootprintIsAClosedGeoJsonPolygon) {
  DIASTEREO_REQUIRE_DATA(rpc, "rpc/rpc_WV2.xml");
  const CommandResult r = run_tool("rpc-info", shell_quoted(rpc) + " --footprint 100");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto f = nlohmann::json::parse(r.out);
  EXPECT_EQ(f["geometry"]["type"], "Polygon");
  const auto& ring = f["geometry"]["coordinates"][0];
  ASSERT_EQ(ring.size(), 5u);
  EXPECT_EQ(ring[0], ring[4]);
  // The WV2 file's IMD gives the product corners: UL lon −0.3883, lat 45.70; LR −0.2612, 45.6087.
  double lon_min = 1e9, lon_max = -1e9, lat_min = 1e9, lat_max = -1e9;
  for (const auto& c : ring) {
    lon_min = std::min(lon_min, c[0].get<double>());
    lon_max = std::max(lon_max, c[0].get<double>());
    lat_min = std::min(lat_min, c[1].get<double>());
    lat_max = std::max(lat_max, c[1].get<double>());
  }
  EXPECT_NEAR(lon_min, -0.3883, 0.02);
  EXPECT_NEAR(lon_max, -0.2612, 0.02);
  EXPECT_NEAR(lat_max, 45.70, 0.02);
  EXPECT_NEAR(lat_min, 45.6087, 0.02);
}

TEST(RpcInfoCli, MissingFileExitsThree) {
  expect_one_line_error(run_tool("rpc-info", "/nonexistent/img.tif"), 3, "/nonexistent/img.tif");
}

TEST(RpcInfoCli, UnsupportedXmlExitsThree) {
  DIASTEREO_REQUIRE_DATA(rpc, "rpc/rpc_unsupported.xml");
  const CommandResult r = run_tool("rpc-info", shell_quoted(rpc));
  expect_one_line_error(r, 3, "rpc_unsupported.xml");
  EXPECT_NE(r.err.find("unsupported RPC format"), std::string::npos) << r.err;
}

// Each broken file gives exit 3 and one line naming the file and the field.
struct BadFile {
  const char* name;
  std::string contents;
  const char* field;  // what the error must name
};
void PrintTo(const BadFile& f, std::ostream* os) {
  *os << f.name;
}
class RpcInfoBadInput : public ::testing::TestWithParam<BadFile> {};

std::string ikonos_like(const std::string& line_off, int coefficients,
                        const std::string& lat_scale) {
  std::string s = "LINE_OFF: " + line_off +
                  "\nSAMP_OFF: 100\nLAT_OFF: 30\nLONG_OFF: -81\n"
                  "HEIGHT_OFF: 10\nLINE_SCALE: 100\nSAMP_SCALE: 100\nLAT_SCALE: " +
                  lat_scale + "\nLONG_SCALE: 0.01\nHEIGHT_SCALE: 500\n";
  for (const char* name : {"LINE_NUM_COEFF", "LINE_DEN_COEFF", "SAMP_NUM_COEFF", "SAMP_DEN_COEFF"})
    for (int i = 1; i <= 20; ++i) {
      if (std::string(name) == "SAMP_DEN_COEFF" && i > coefficients) break;
      s += std::string(name) + "_" + std::to_string(i) + ": " + (i == 1 ? "1" : "0") + "\n";
    }
  return s;
}

TEST_P(RpcInfoBadInput, ExitsThreeNamingFileAndField) {
  ScratchDir dir;
  const std::string& contents = GetParam().contents;
  const std::string field = GetParam().field;
  const auto path = dir / "bad_RPC.TXT";
  write_text(path, contents);
  const CommandResult r = run_tool("rpc-info", shell_quoted(path));
  expect_one_line_error(r, 3, "bad_RPC.TXT");
  EXPECT_NE(r.err.find(field), std::string::npos) << "field " << field << " not named: " << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RpcInfoBadInput,
    ::testing::Values(BadFile{"GarbledNumber", ikonos_like("12a4", 20, "0.01"), "LINE_OFF"},
                      BadFile{"NineteenCoefficients", ikonos_like("100", 19, "0.01"),
                              "SAMP_DEN_COEFF"},
                      BadFile{"ZeroScale", ikonos_like("100", 20, "0"), "LAT_SCALE"},
                      BadFile{"NotANumber", ikonos_like("nan", 20, "0.01"), "LINE_OFF"},
                      BadFile{"Infinite", ikonos_like("100", 20, "inf"), "LAT_SCALE"}),
    [](const ::testing::TestParamInfo<BadFile>& info) { return std::string(info.param.name); });

TEST(RpcInfoCli, EmptyAndBinaryFilesExitThree) {
  ScratchDir dir;
  write_text(dir / "empty.txt", "");
  expect_one_line_error(run_tool("rpc-info", shell_quoted(dir / "empty.txt")), 3, "empty.txt");
  std::string bytes(4096, '\0');
  std::mt19937 rng(1);
  for (char& c : bytes) c = static_cast<char>(rng());
  write_text(dir / "noise.bin", bytes);
  expect_one_line_error(run_tool("rpc-info", shell_quoted(dir / "noise.bin")), 3, "noise.bin");
}

}  // namespace
}  // namespace diastereo::test
