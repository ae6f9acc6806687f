// lightglue-match and pair-classify run as a user runs them: outputs, exit codes, errors.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Three small views of one town: a and b a minute apart in March, c in September.
const char* kScene = R"({"scene": {"size_m": 96},
  "views": [{"name": "a", "datetime_utc": "2015-03-01T16:00:00Z", "incidence_deg": 12, "azimuth_deg": 30, "width": 192, "height": 192},
            {"name": "b", "datetime_utc": "2015-03-01T16:01:00Z", "incidence_deg": 14, "azimuth_deg": 160, "width": 192, "height": 192},
            {"name": "c", "datetime_utc": "2015-09-01T16:00:00Z", "incidence_deg": 14, "azimuth_deg": 100, "width": 192, "height": 192, "season": "snow"}]})";

class MatchCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir;
    write_text(*dir_ / "scene.json", kScene);
    const CommandResult r =
        run_tool("synth-scene", "--scene " + shell_quoted(*dir_ / "scene.json") + " --out " +
                                    shell_quoted(views()) + " -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // The same pixels without RPC and without a date.
    io::write_raster(*dir_ / "plain.tif", io::read_raster(views() / "a.tif"));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path views() { return dir_->path() / "views"; }
  static fs::path view(const std::string& name) { return views() / (name + ".tif"); }
  static fs::path out(const std::string& name) { return dir_->path() / name; }

  static ScratchDir* dir_;
};

ScratchDir* MatchCli::dir_ = nullptr;

void expect_error(const CommandResult& r, int code, const std::string& what) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << "expected '" << what << "' in: " << r.err;
}

TEST_F(MatchCli, MatchesASyntheticPairWithTheRpcFilter) {
  const CommandResult r =
      run_tool("lightglue-match", shell_quoted(view("a")) + " " + shell_quoted(view("b")) + " -o " +
                                      shell_quoted(out("ab.json")) + " --rpc-filter --png " +
                                      shell_quoted(out("ab.png")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("in the RPC epipolar band"), std::string::npos) << r.err;
  const json doc = json::parse(read_text(out("ab.json")));
  EXPECT_EQ(doc["schema"], "diastereo.matches");
  EXPECT_EQ(doc["method"], "sift");
  EXPECT_EQ(doc["left"], "views/a.tif");
  EXPECT_EQ(doc["params"]["rpc_filter"], true);
  EXPECT_GT(doc["matches"].size(), 20u);
  EXPECT_EQ(doc["count"], doc["matches"].size());
  EXPECT_EQ(doc["stats"]["matches"], doc["matches"].size());
  // The picture shows both views side by side.
  const io::RasterInfo png = io::raster_info(out("ab.png"));
  EXPECT_EQ(png.driver, "PNG");
  EXPECT_EQ(png.width, 2 * 192);
  EXPECT_EQ(png.height, 192);
  EXPECT_EQ(png.band_count(), 3);
}

TEST_F(MatchCli, IdenticalImagesMatchWithZeroOffset) {
  const CommandResult r =
      run_tool("lightglue-match", shell_quoted(view("a")) + " " + shell_quoted(view("a")) + " -o " +
                                      shell_quoted(out("aa.csv")) + " --csv -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const std::string csv = read_text(out("aa.csv"));
  ASSERT_EQ(csv.rfind("x_left,y_left,x_right,y_right,score\n", 0), 0u);
  std::istringstream in(csv.substr(csv.find('\n') + 1));
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    double xl, yl, xr, yr, s;
    char c;
    std::istringstream row(line);
    ASSERT_TRUE(row >> xl >> c >> yl >> c >> xr >> c >> yr >> c >> s) << line;
    EXPECT_EQ(xl, xr) << line;
    EXPECT_EQ(yl, yr) << line;
    ++rows;
  }
  EXPECT_GT(rows, 100);
  const json sidecar = json::parse(read_text(out("aa.json")));
  EXPECT_EQ(sidecar["matches_file"], "aa.csv");
  EXPECT_EQ(sidecar["count"], rows);
}

TEST_F(MatchCli, RoiKeepsTheLeftPointsInsideIt) {
  const CommandResult r =
      run_tool("lightglue-match", shell_quoted(view("a")) + " " + shell_quoted(view("b")) + " -o " +
                                      shell_quoted(out("roi.json")) + " --roi 20 30 150 140 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json doc = json::parse(read_text(out("roi.json")));
  EXPECT_EQ(doc["params"]["roi"], json({20, 30, 150, 140}));
  ASSERT_GT(doc["matches"].size(), 10u);
  for (const json& m : doc["matches"]) {
    EXPECT_GE(m[0].get<double>(), 19.5);
    EXPECT_LE(m[0].get<double>(), 169.5);
    EXPECT_GE(m[1].get<double>(), 29.5);
    EXPECT_LE(m[1].get<double>(), 169.5);
  }
  // The right window is the ROI's footprint from the RPCs, wider than the ROI itself.
  const json right = doc["params"]["right_window"];
  EXPECT_GT(right[2].get<int>(), 150);
}

TEST_F(MatchCli, MissingFileExitsThree) {
  expect_error(
      run_tool("lightglue-match", shell_quoted(out("none.tif")) + " " + shell_quoted(view("b")) +
                                      " -o " + shell_quoted(out("m.json")) + " -q"),
      3, "none.tif");
  EXPECT_FALSE(fs::exists(out("m.json")));
}

TEST_F(MatchCli, BadOptionsExitTwo) {
  const std::string pair = shell_quoted(view("a")) + " " + shell_quoted(view("b"));
  expect_error(run_tool("lightglue-match", pair + " -o m.json --method orb"), 2, "--method");
  expect_error(run_tool("lightglue-match", pair + " -o m.json --ratio -1"), 2, "--ratio");
  expect_error(run_tool("lightglue-match", pair + " -o m.json --roi 1 2 3"), 2, "--roi");
  expect_error(run_tool("lightglue-match", pair + " -o m.json --frobnicate"), 2, "--frobnicate");
  expect_error(run_tool("lightglue-match", pair), 2, "--output");
  expect_error(run_tool("lightglue-match", pair + " -o " + shell_quoted(out("m.json")) + " --csv"),
               2, ".csv");
  expect_error(run_tool("lightglue-match",
                        pair + " -o " + shell_quoted(out("m.json")) + " --roi 150 150 100 100"),
               2, "not inside");
  // Keypoints are written for the learned method only: refused before any work or output.
  expect_error(run_tool("lightglue-match", pair + " -o " + shell_quoted(out("f.json")) +
                                               " --features " + shell_quoted(out("kp.json"))),
               2, "method disk-lightglue");
  EXPECT_FALSE(fs::exists(out("f.json")));
  EXPECT_FALSE(fs::exists(out("kp.json")));
}

TEST_F(MatchCli, RpcFilterOnAnImageWithoutRpcExitsThree) {
  const CommandResult r =
      run_tool("lightglue-match", shell_quoted(out("plain.tif")) + " " + shell_quoted(view("b")) +
                                      " -o " + shell_quoted(out("m.json")) + " --rpc-filter -q");
  expect_error(r, 3, "plain.tif");
  EXPECT_NE(r.err.find("RPC"), std::string::npos) << r.err;
  // Without the filter the same pair matches fine: the pixels are those of view a.
  EXPECT_EQ(
      run_tool("lightglue-match", shell_quoted(out("plain.tif")) + " " + shell_quoted(view("a")) +
                                      " -o " + shell_quoted(out("plain.json")) + " -q")
          .exit_code,
      0);
}

TEST_F(MatchCli, LearnedMethodSaysWhatItNeeds) {
  const std::string pair = shell_quoted(view("a")) + " " + shell_quoted(view("b")) + " -o " +
                           shell_quoted(out("m.json")) + " -q";
  expect_error(run_tool("lightglue-match", pair + " --method disk-lightglue"), 2, "model file");
#if defined(DIASTEREO_WITH_TORCH)
  expect_error(run_tool("lightglue-match",
                        pair + " --method disk-lightglue --model " + shell_quoted(out("none.pt"))),
               3, "none.pt");
#else
  // Without LibTorch the model is never opened: the build itself is what is missing.
  expect_error(run_tool("lightglue-match",
                        pair + " --method disk-lightglue --model " + shell_quoted(out("none.pt"))),
               2, "rebuild with LibTorch");
#endif
}

TEST_F(MatchCli, PairClassifyLabelsByDateAndReportsTheCount) {
  const CommandResult r =
      run_tool("pair-classify", shell_quoted(view("a")) + " " + shell_quoted(view("b")) + " " +
                                    shell_quoted(view("c")) + " --screen none -o " +
                                    shell_quoted(out("pairs.csv")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("3 pairs: 1 synchronic, 2 diachronic"), std::string::npos) << r.err;
  std::istringstream csv(read_text(out("pairs.csv")));
  std::string header, ab, ac, bc;
  std::getline(csv, header), std::getline(csv, ab), std::getline(csv, ac), std::getline(csv, bc);
  EXPECT_EQ(header, "left,right,days,sift_matches,label");
  // 1 March against 1 September: 184 days apart, 181 around the year.
  EXPECT_EQ(ab.rfind(view("a").string() + "," + view("b").string() + ",0,", 0), 0u) << ab;
  EXPECT_NE(ab.find(",synchronic"), std::string::npos) << ab;
  EXPECT_EQ(ac.rfind(view("a").string() + "," + view("c").string() + ",181,", 0), 0u) << ac;
  EXPECT_NE(ac.find(",diachronic"), std::string::npos) << ac;
  const json sidecar = json::parse(read_text(out("pairs.json")));
  EXPECT_EQ(sidecar["schema"], "diastereo.pair_labels");
  EXPECT_EQ(sidecar["inputs"]["images"][2]["date"], "2015-09-01");
  EXPECT_EQ(sidecar["inputs"]["images"][2]["date_source"], "TIFFTAG_DATETIME");
  EXPECT_EQ(sidecar["params"]["min_matches"], 40);
}

TEST_F(MatchCli, PairClassifyTakesDatesFromACsv) {
  write_text(out("dates.csv"), "image,datetime\nplain.tif,2015-03-20T10:00:00Z\n");
  const CommandResult r =
      run_tool("pair-classify", shell_quoted(out("plain.tif")) + " " + shell_quoted(view("b")) +
                                    " --dates " + shell_quoted(out("dates.csv")) +
                                    " --pairs given -q -o " + shell_quoted(out("p2.csv")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = read_text(out("p2.csv"));
  EXPECT_NE(csv.find(",19,"), std::string::npos) << csv;  // 20 March against 1 March
}

TEST_F(MatchCli, PairClassifyErrors) {
  expect_error(
      run_tool("pair-classify", shell_quoted(out("plain.tif")) + " " + shell_quoted(view("b")) +
                                    " -q -o " + shell_quoted(out("p3.csv"))),
      3, "no acquisition date");
  expect_error(run_tool("pair-classify", shell_quoted(view("a")) + " " + shell_quoted(view("b")) +
                                             " " + shell_quoted(view("c")) + " --pairs given -o " +
                                             shell_quoted(out("p3.csv"))),
               2, "odd");
  expect_error(run_tool("pair-classify", shell_quoted(view("a")) + " " + shell_quoted(view("b")) +
                                             " --max-days 400 -o " + shell_quoted(out("p3.csv"))),
               2, "--max-days");
  EXPECT_FALSE(fs::exists(out("p3.csv")));
}

}  // namespace
}  // namespace diastereo::test
