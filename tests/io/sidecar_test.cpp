// Sidecar JSON: the common fields, exact doubles, every refusal of read_sidecar naming the file
// and the field, relative paths that survive moving a folder, and typed field access.

#include "diastereo/io/sidecar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>

#include "diastereo/core/error.hpp"
#include "support/test_support.hpp"

namespace diastereo::io {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::ScratchDir;
using test::contains;

using test::error_from;


Provenance example_provenance() {
  return {"rpc-rectify", "0.1.0", "rpc-rectify left.tif right.tif -o out", "2024-05-01T10:20:30Z"};
}

json rectification_sidecar() {
  return make_sidecar("rectification", example_provenance(), {{"left", "left.tif"}},
                      {{"margin", 10}});
}

TEST(Sidecar, MakeSidecarHasTheCommonFields) {
  const json sidecar = rectification_sidecar();
  EXPECT_EQ(sidecar["schema"], "diastereo.rectification");
  EXPECT_EQ(sidecar["schema_version"], 1);
  EXPECT_EQ(sidecar["tool"], "rpc-rectify");
  EXPECT_EQ(sidecar["tool_version"], "0.1.0");
  EXPECT_EQ(sidecar["command_line"], "rpc-rectify left.tif right.tif -o out");
  EXPECT_EQ(sidecar["created_utc"], "2024-05-01T10:20:30Z");
  EXPECT_EQ(sidecar["inputs"]["left"], "left.tif");
  EXPECT_EQ(sidecar["params"]["margin"], 10);
}

TEST(Sidecar, CreationTimeDefaultsToNowInUtc) {
  const std::regex iso8601(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z)");
  EXPECT_TRUE(std::regex_match(now_utc_iso8601(), iso8601)) << now_utc_iso8601();
  const json sidecar =
      make_sidecar("dsm", Provenance{"rasterize-dsm", "0.1.0", "x", ""}, nullptr, nullptr);
  EXPECT_TRUE(std::regex_match(sidecar["created_utc"].get<std::string>(), iso8601));
  EXPECT_TRUE(sidecar["inputs"].is_object());
  EXPECT_TRUE(sidecar["params"].is_object());
}

TEST(Sidecar, WriteIsPrettyAtomicAndDoublesRoundTripExactly) {
  ScratchDir dir;
  const fs::path path = dir / "rect.json";
  const std::vector<double> values{0.1,
                                   1.0 / 3.0,
                                   -2.0 / 7.0,
                                   1e-300,
                                   std::numeric_limits<double>::denorm_min(),
                                   std::numeric_limits<double>::max(),
                                   123456789.123456789,
                                   -0.0};
  json sidecar = rectification_sidecar();
  sidecar["H_left"] = values;
  write_sidecar(path, sidecar);

  const std::string text = test::read_text(path);
  EXPECT_TRUE(contains(text, "\n  \"schema\": \"diastereo.rectification\"")) << text;
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);

  const json back = read_sidecar(path, "rectification");
  const std::vector<double> read_values = back["H_left"].get<std::vector<double>>();
  ASSERT_EQ(read_values.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(read_values[i], values[i]) << i;
    EXPECT_EQ(std::signbit(read_values[i]), std::signbit(values[i])) << i;
  }
  EXPECT_EQ(back, sidecar);
}

TEST(Sidecar, NonFiniteNumbersAreRefusedNamingTheField) {
  ScratchDir dir;
  json sidecar = rectification_sidecar();
  sidecar["params"]["disparity_range"] = {-5.0, std::numeric_limits<double>::quiet_NaN()};
  const Error error = error_from([&] { write_sidecar(dir / "rect.json", sidecar); });
  EXPECT_EQ(error.kind(), ErrorKind::Runtime);
  EXPECT_TRUE(contains(error.what(), "/params/disparity_range/1")) << error.what();
  EXPECT_FALSE(fs::exists(dir / "rect.json"));
}

TEST(Sidecar, ExistingSidecarIsReplaced) {
  ScratchDir dir;
  const fs::path path = dir / "rect.json";
  write_sidecar(path, rectification_sidecar());
  json newer = rectification_sidecar();
  newer["params"]["margin"] = 20;
  write_sidecar(path, newer);
  EXPECT_EQ(read_sidecar(path, "rectification")["params"]["margin"], 20);
}

struct ReadFailure {
  std::string text;
  std::vector<std::string> message_parts;
};

TEST(Sidecar, ReadRefusesWhatItDoesNotKnowNamingFileAndField) {
  ScratchDir dir;
  const std::vector<ReadFailure> cases{
      {"{\n  \"schema\": \"diastereo.rectification\",\n  oops\n}", {"not valid JSON", "line 3"}},
      {"[1, 2]", {"JSON object", "array"}},
      {R"({"schema_version": 1})", {"/schema", "missing", "diastereo.rectification"}},
      {R"({"schema": 7, "schema_version": 1})", {"/schema", "number"}},
      {R"({"schema": "diastereo.disparity", "schema_version": 1})",
       {"/schema", "\"diastereo.disparity\"", "expected \"diastereo.rectification\""}},
      {R"({"schema": "diastereo.rectification"})", {"/schema_version", "missing"}},
      {R"({"schema": "diastereo.rectification", "schema_version": "1"})",
       {"/schema_version", "string"}},
      {R"({"schema": "diastereo.rectification", "schema_version": 2})",
       {"/schema_version is 2", "versions 1 to 1"}},
      {R"({"schema": "diastereo.rectification", "schema_version": 0})", {"/schema_version is 0"}},
  };
  for (const ReadFailure& failure : cases) {
    const fs::path path = dir / "case.json";
    test::write_text(path, failure.text);
    const Error error = error_from([&] { read_sidecar(path, "rectification"); });
    EXPECT_EQ(error.kind(), ErrorKind::Input) << failure.text;
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
    for (const std::string& part : failure.message_parts)
      EXPECT_TRUE(contains(message, part)) << "'" << part << "' not in: " << message;
  }
}

TEST(Sidecar, MissingFileIsAnInputError) {
  ScratchDir dir;
  const Error error = error_from([&] { read_sidecar(dir / "absent.json", "dsm"); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_EQ(std::string(error.what()), (dir / "absent.json").string() + ": file not found");
}

TEST(Sidecar, NewerVersionIsReadWhenTheReaderSupportsIt) {
  ScratchDir dir;
  const fs::path path = dir / "v2.json";
  test::write_text(path, R"({"schema": "diastereo.dsm", "schema_version": 2})");
  EXPECT_EQ(read_sidecar(path, "dsm", 2)["schema_version"], 2);
}

TEST(SidecarPaths, SidecarPathReplacesTheExtension) {
  EXPECT_EQ(sidecar_path_for("out/left_rect.tif"), fs::path("out/left_rect.json"));
  EXPECT_EQ(sidecar_path_for("cloud.ply"), fs::path("cloud.json"));
  EXPECT_EQ(sidecar_path_for("a/tile.0_0.tif"), fs::path("a/tile.0_0.json"));
  EXPECT_EQ(sidecar_path_for("noextension"), fs::path("noextension.json"));
  EXPECT_EQ(sidecar_path_for("matches.json"), fs::path("matches.sidecar.json"));
  EXPECT_EQ(error_from([] { sidecar_path_for(""); }).kind(), ErrorKind::Usage);
}

TEST(SidecarPaths, StoredPathsAreRelativeToTheSidecarFolder) {
  const fs::path root = "/data/run";
  EXPECT_EQ(path_for_sidecar(root / "out/rect.json", root / "out/rect.tif"), "rect.tif");
  EXPECT_EQ(path_for_sidecar(root / "out/rect.json", root / "out/tiles/t0.tif"), "tiles/t0.tif");
  EXPECT_EQ(path_for_sidecar(root / "out/rect.json", root / "in/left.tif"), "../in/left.tif");
  EXPECT_EQ(path_for_sidecar(root / "out/./rect.json", root / "in/../out/x.tif"), "x.tif");
}

TEST(SidecarPaths, RelativeArgumentsAreTakenFromTheWorkingFolder) {
  const fs::path cwd = fs::current_path();
  EXPECT_EQ(path_for_sidecar("out/rect.json", "in/left.tif"), "../in/left.tif");
  EXPECT_EQ(path_for_sidecar("out/rect.json", cwd / "out/rect.tif"), "rect.tif");
  EXPECT_EQ(path_for_sidecar("rect.json", "left.tif"), "left.tif");
}

TEST(SidecarPaths, ResolveKeepsAbsolutePathsAndResolvesRelativeOnes) {
  EXPECT_EQ(resolve_from_sidecar("/data/run/out/rect.json", "/images/left.tif"),
            fs::path("/images/left.tif"));
  EXPECT_EQ(resolve_from_sidecar("/data/run/out/rect.json", "../in/left.tif"),
            fs::path("/data/run/in/left.tif"));
  EXPECT_EQ(resolve_from_sidecar("rect.json", "left.tif"), fs::path("left.tif"));
  const Error error = error_from([] { resolve_from_sidecar("/data/rect.json", ""); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_TRUE(contains(error.what(), "/data/rect.json"));
}

TEST(SidecarPaths, MovingTheFolderKeepsStoredPathsResolvable) {
  ScratchDir dir;
  const fs::path before = dir / "project";
  fs::create_directories(before / "in");
  fs::create_directories(before / "out");
  test::write_text(before / "in/left.tif", "left");
  test::write_text(before / "out/rect.tif", "rect");
  const fs::path sidecar_path = before / "out/rect.json";
  json sidecar = rectification_sidecar();
  sidecar["inputs"]["left"] = path_for_sidecar(sidecar_path, before / "in/left.tif");
  sidecar["rectified"] = path_for_sidecar(sidecar_path, before / "out/rect.tif");
  write_sidecar(sidecar_path, sidecar);

  const fs::path after = dir / "moved/elsewhere";
  fs::create_directories(after.parent_path());
  fs::rename(before, after);
  const fs::path moved_sidecar = after / "out/rect.json";
  const json back = read_sidecar(moved_sidecar, "rectification");
  const fs::path left = resolve_from_sidecar(moved_sidecar, back["inputs"]["left"]);
  const fs::path rectified = resolve_from_sidecar(moved_sidecar, back["rectified"]);
  EXPECT_EQ(test::read_text(left), "left");
  EXPECT_EQ(test::read_text(rectified), "rect");
}

TEST(SidecarFields, TypedFieldsAreReturned) {
  const json doc = json::parse(R"({
    "params": {"tile_size": [512, 256], "margin": 10, "scale": 0.5, "flip": true,
               "method": "sgm", "count": 3000000000}
  })");
  const fs::path file = "rect.json";
  EXPECT_EQ(sidecar_field<int>(doc, "/params/margin", file), 10);
  EXPECT_EQ(sidecar_field<double>(doc, "/params/margin", file), 10.0);
  EXPECT_EQ(sidecar_field<double>(doc, "/params/scale", file), 0.5);
  EXPECT_EQ(sidecar_field<bool>(doc, "/params/flip", file), true);
  EXPECT_EQ(sidecar_field<std::string>(doc, "/params/method", file), "sgm");
  EXPECT_EQ(sidecar_field<int>(doc, "/params/tile_size/1", file), 256);
  EXPECT_EQ((sidecar_field<std::vector<int>>(doc, "/params/tile_size", file)),
            (std::vector<int>{512, 256}));
  EXPECT_EQ(sidecar_field<std::int64_t>(doc, "/params/count", file), 3000000000);
  EXPECT_EQ(sidecar_field<json>(doc, "/params/tile_size", file).size(), 2u);
  EXPECT_EQ(sidecar_field_or<int>(doc, "/params/absent", file, 7), 7);
  EXPECT_EQ(sidecar_field_or<int>(doc, "/params/margin", file, 7), 10);
}

TEST(SidecarFields, MissingOrMistypedFieldsNameTheFileAndPointer) {
  const json doc = json::parse(R"({"params": {"margin": 2.5, "name": "x", "count": 3000000000,
                                              "negative": -1, "big": 300, "list": [1, "a"]}})");
  const fs::path file = "/out/rect.json";
  auto expect_input_error = [&](auto call, const std::string& pointer, const std::string& part) {
    const Error error = error_from(call);
    EXPECT_EQ(error.kind(), ErrorKind::Input);
    const std::string message = error.what();
    EXPECT_EQ(message.rfind("/out/rect.json: field " + pointer, 0), 0u) << message;
    EXPECT_TRUE(contains(message, part)) << "'" << part << "' not in: " << message;
  };
  expect_input_error([&] { sidecar_field<int>(doc, "/params/absent", file); }, "/params/absent",
                     "missing");
  expect_input_error([&] { sidecar_field<int>(doc, "/nothing/below", file); }, "/nothing/below",
                     "missing");
  expect_input_error([&] { sidecar_field<int>(doc, "/params/list/5", file); }, "/params/list/5",
                     "missing");
  expect_input_error([&] { sidecar_field<int>(doc, "/params/margin", file); }, "/params/margin",
                     "expected an integer");
  expect_input_error([&] { sidecar_field<double>(doc, "/params/name", file); }, "/params/name",
                     "string");
  expect_input_error([&] { sidecar_field<int>(doc, "/params/count", file); }, "/params/count",
                     "2147483647");
  expect_input_error([&] { sidecar_field<unsigned>(doc, "/params/negative", file); },
                     "/params/negative", "expected an integer from 0");
  expect_input_error([&] { sidecar_field<std::uint8_t>(doc, "/params/big", file); }, "/params/big",
                     "to 255");
  expect_input_error([&] { sidecar_field<bool>(doc, "/params/big", file); }, "/params/big",
                     "boolean");
  expect_input_error([&] { sidecar_field<std::vector<int>>(doc, "/params/list", file); },
                     "/params/list", "array");
  expect_input_error([&] { sidecar_field_or<int>(doc, "/params/name", file, 0); }, "/params/name",
                     "string");
}

TEST(SidecarFields, ProgrammaticIntegersAreCheckedLikeParsedOnes) {
  json doc;
  doc["a"] = 5;  // stored as a signed integer
  doc["b"] = -3;
  EXPECT_EQ(sidecar_field<std::uint8_t>(doc, "/a", "x.json"), 5);
  EXPECT_EQ(error_from([&] { sidecar_field<std::uint8_t>(doc, "/b", "x.json"); }).kind(),
            ErrorKind::Input);
}

}  // namespace
}  // namespace diastereo::io

namespace diastereo::io {
namespace {

// Found by tests/fuzz/sidecar_fuzz (corpus/sidecar/regression_number_overflow): a number beyond
// double's range is a JSON error of another class than a syntax error, and escaped as an
// uncaught nlohmann exception (a crash) instead of an input error naming the file.
TEST(Sidecar, NumberBeyondDoubleIsAnInputErrorNotACrash) {
  test::ScratchDir dir;
  test::write_text(dir / "x.json", R"({"schema": "diastereo.disparity", "v": 3.4e5466})");
  const Error e = test::error_from([&] { read_sidecar(dir / "x.json", "disparity"); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(e.what()).find("x.json"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace diastereo::io
