// synth-scene run as a user runs it.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

std::string q(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

const char* kSmall = R"({"scene": {"size_m": 96},
  "views": [{"name": "a", "datetime_utc": "2015-03-01T16:00:00Z", "width": 192, "height": 192, "supersampling": 1},
            {"name": "b", "datetime_utc": "2015-03-01T16:01:00Z", "azimuth_deg": 90, "width": 192, "height": 192, "supersampling": 1}]})";

TEST(SynthSceneCli, WritesTheDatasetFiles) {
  ScratchDir dir;
  write_text(dir / "scene.json", kSmall);
  const CommandResult r =
      run_tool("synth-scene", "--scene " + q(dir / "scene.json") + " --out " + q(dir / "out") +
                                  " --quicklook --write-xyz --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // --quiet
  for (const char* f :
       {"gt_dsm.tif", "gt_cls.tif", "a.tif", "a.json", "a.png", "a.xyz.tif", "b.tif", "scene.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  // The views' images carry their RPC and date for every RPC-aware tool.
  const CommandResult info = run_tool("rpc-info", q(dir / "out" / "a.tif") + " --json");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["image_size"], nlohmann::json({192, 192}));
}

TEST(SynthSceneCli, BadScenesExitTwoWithTheKeyNamed) {
  ScratchDir dir;
  const auto expect_refused = [&](const std::string& json, const std::string& named) {
    write_text(dir / "bad.json", json);
    const CommandResult r =
        run_tool("synth-scene", "--scene " + q(dir / "bad.json") + " --out " + q(dir / "o"));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(named), std::string::npos) << r.err;
  };
  expect_refused(R"({"scene": {"size_m": 96, "colour": "red"}})", "colour");
  expect_refused(R"({"scene": {"size_m": -96}})", "size");
  expect_refused(R"({"views": [{"name": "a", "sun_elevation_deg": 95, "sun_azimuth_deg": 10}]})",
                 "sun elevation");
  expect_refused(R"({"views": [{"name": "a", "datetime_utc": "2015-03-01T03:00:00Z"}]})",
                 "below the horizon");
  expect_refused(R"({"scene": {"seed": "x"}})", "seed");
  EXPECT_FALSE(std::filesystem::exists(dir / "o")) << "a refused spec must not leave outputs";
}

TEST(SynthSceneCli, MalformedJsonExitsThree) {
  ScratchDir dir;
  write_text(dir / "bad.json", "{\"scene\": ");
  const CommandResult r =
      run_tool("synth-scene", "--scene " + q(dir / "bad.json") + " --out " + q(dir / "o"));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
}

TEST(SynthSceneCli, UnknownPresetIsAUsageError) {
  ScratchDir dir;
  const CommandResult r =
      run_tool("synth-scene", "--preset winterwonderland --out " + q(dir / "o"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("winterwonderland"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace diastereo::test
