// Match files: exact round trips in both formats, and clear refusals of broken files.

#include "diastereo/match/match_io.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>

#include "diastereo/io/sidecar.hpp"
#include "support/test_support.hpp"

namespace diastereo::match {
namespace {

namespace fs = std::filesystem;
using diastereo::test::error_from;
using diastereo::test::ScratchDir;
using diastereo::test::write_text;

// Values that print badly unless written in their shortest exact form.
Matches awkward_matches() {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  Matches m = {{{0, 0}, {0, 0}, 0},
               {{0.1, 1.0 / 3}, {-0.0, 1e-300}, 1},
               {{40000.123456789, 2.5e-7}, {39999.87654321, 123456.5}, 0.999999999}};
  for (int i = 0; i < 200; ++i)
    m.push_back({{1e4 * u(rng), 1e4 * u(rng)}, {1e4 * u(rng), 1e4 * u(rng)}, std::abs(u(rng))});
  return m;
}

MatchFileInfo info() {
  return {{"test", "0", "test", "2000-01-01T00:00:00Z"}, {{"ratio", 0.8}}, {{"matches", 203}}};
}

void expect_bit_identical(const Matches& a, const Matches& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].left, b[i].left) << i;
    EXPECT_EQ(a[i].right, b[i].right) << i;
    EXPECT_EQ(a[i].score, b[i].score) << i;
    EXPECT_EQ(std::signbit(a[i].right.x), std::signbit(b[i].right.x)) << i;
  }
}

class BothFormats : public ::testing::TestWithParam<std::string> {};

INSTANTIATE_TEST_SUITE_P(MatchFile, BothFormats, ::testing::Values("json", "csv"));

TEST_P(BothFormats, RoundTripIsExact) {
  ScratchDir dir;
  const fs::path file = dir / ("sub/m." + GetParam());
  fs::create_directories(file.parent_path());
  const MatchSet set{dir / "a.tif", dir / "b.tif", "sift", awkward_matches()};
  write_matches(file, set, info());
  const MatchSet back = read_matches(file);
  expect_bit_identical(back.matches, set.matches);
  EXPECT_EQ(back.left, set.left);
  EXPECT_EQ(back.right, set.right);
  EXPECT_EQ(back.method, "sift");
  // Paths are stored relative to the file, so the folder can move.
  const fs::path described = GetParam() == "json" ? file : io::sidecar_path_for(file);
  const nlohmann::json doc = io::read_sidecar(described, "matches");
  EXPECT_EQ(doc["left"], "../a.tif");
  EXPECT_EQ(doc["params"]["ratio"], 0.8);
  EXPECT_EQ(doc["count"], set.matches.size());
  EXPECT_FALSE(fs::exists(file.string() + ".tmp-" + std::to_string(getpid())));
}

TEST_P(BothFormats, EmptyListRoundTrips) {
  ScratchDir dir;
  const fs::path file = dir / ("m." + GetParam());
  write_matches(file, {dir / "a.tif", dir / "b.tif", "akaze", {}}, info());
  EXPECT_TRUE(read_matches(file).matches.empty());
}

TEST(MatchFile, CsvLooksAsDocumented) {
  ScratchDir dir;
  write_matches(dir / "m.csv",
                {dir / "a.tif", dir / "b.tif", "sift", {{{1.5, 2}, {3.25, -4}, 0.5}}}, info());
  EXPECT_EQ(diastereo::test::read_text(dir / "m.csv"),
            "x_left,y_left,x_right,y_right,score\n1.5,2,3.25,-4,0.5\n");
  const nlohmann::json sidecar = io::read_sidecar(dir / "m.json", "matches");
  EXPECT_EQ(sidecar["matches_file"], "m.csv");
  EXPECT_FALSE(sidecar.contains("matches"));
}

TEST(MatchFile, BareCsvWithoutSidecarReads) {
  ScratchDir dir;
  write_text(dir / "m.csv", "x_left, y_left, x_right, y_right, score\r\n1,2,3,4,0.5\r\n\n");
  const MatchSet set = read_matches(dir / "m.csv");
  ASSERT_EQ(set.matches.size(), 1u);
  EXPECT_EQ(set.matches[0].right, (Point2{3, 4}));
  EXPECT_TRUE(set.left.empty());
}

TEST(MatchFile, NonFiniteValuesAreRefusedOnWrite) {
  ScratchDir dir;
  const MatchSet bad{"a", "b", "sift", {{{1, NAN}, {3, 4}, 0}}};
  const Error e = error_from([&] { write_matches(dir / "m.json", bad, info()); });
  EXPECT_NE(std::string(e.what()).find("y_left"), std::string::npos) << e.what();
  EXPECT_FALSE(fs::exists(dir / "m.json"));
}

struct BadFile {
  std::string name, text, expected;  // the message must contain `expected`
};

class BrokenFiles : public ::testing::TestWithParam<BadFile> {};

INSTANTIATE_TEST_SUITE_P(
    MatchFile, BrokenFiles,
    ::testing::Values(
        BadFile{"schema.json", R"({"schema": "diastereo.dsm", "schema_version": 1})", "schema"},
        BadFile{"version.json", R"({"schema": "diastereo.matches", "schema_version": 7})",
                "schema_version"},
        BadFile{"no_list.json", R"({"schema": "diastereo.matches", "schema_version": 1})",
                "/matches is missing"},
        BadFile{
            "short_row.json",
            R"({"schema": "diastereo.matches", "schema_version": 1, "matches": [[1,2,3,4,0],[1,2,3,4]]})",
            "/matches/1"},
        BadFile{
            "text_value.json",
            R"({"schema": "diastereo.matches", "schema_version": 1, "matches": [[1,2,"3",4,0]]})",
            "/matches/0/2"},
        BadFile{
            "count.json",
            R"({"schema": "diastereo.matches", "schema_version": 1, "count": 3, "matches": [[1,2,3,4,0]]})",
            "count"},
        BadFile{"truncated.json", R"({"schema": "diastereo.matches", "matches": [[1,2,)", "JSON"},
        BadFile{"header.csv", "x,y,x2,y2,s\n1,2,3,4,0\n", "header"},
        BadFile{"empty.csv", "", "empty"},
        BadFile{"fields.csv", "x_left,y_left,x_right,y_right,score\n1,2,3,4\n", ":2: expected 5"},
        BadFile{"number.csv", "x_left,y_left,x_right,y_right,score\n1,2,3,4,0\n1,2,x3,4,0\n",
                ":3: column x_right = 'x3'"},
        BadFile{"nan.csv", "x_left,y_left,x_right,y_right,score\nnan,2,3,4,0\n", "x_left"}),
    [](const auto& info) {
      std::string name = info.param.name;
      for (char& c : name)
        if (c == '.') c = '_';
      return name;
    });

TEST_P(BrokenFiles, AreRefusedNamingTheFileAndTheField) {
  ScratchDir dir;
  write_text(dir / GetParam().name, GetParam().text);
  const Error e = error_from([&] { read_matches(dir / GetParam().name); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  const std::string message = e.what();
  EXPECT_NE(message.find(GetParam().name), std::string::npos) << message;
  EXPECT_NE(message.find(GetParam().expected), std::string::npos) << message;
}

TEST(MatchFile, CsvWhoseSidecarCountDisagreesIsRefused) {
  ScratchDir dir;
  write_matches(dir / "m.csv", {"a", "b", "sift", awkward_matches()}, info());
  const std::string text = diastereo::test::read_text(dir / "m.csv");
  // Cut after a complete line, as a full disk or an interrupted copy would.
  write_text(dir / "m.csv", text.substr(0, text.find('\n', text.size() / 2) + 1));
  const Error e = error_from([&] { read_matches(dir / "m.csv"); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(e.what()).find("m.csv"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("/count = 203"), std::string::npos) << e.what();
}

TEST(MatchFile, MissingFileIsAnInputError) {
  ScratchDir dir;
  EXPECT_EQ(error_from([&] { read_matches(dir / "none.json"); }).kind(), ErrorKind::Input);
  EXPECT_EQ(error_from([&] { read_matches(dir / "none.csv"); }).kind(), ErrorKind::Input);
}

}  // namespace
}  // namespace diastereo::match
