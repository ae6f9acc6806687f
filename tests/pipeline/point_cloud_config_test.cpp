// The config's point_cloud section: the format of every unit's cloud, checked when the config
// is loaded and written back by to_json; a format change changes every unit's fingerprint, so
// a rerun recomputes the clouds instead of merging the other format's.

#include <gtest/gtest.h>

#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/config.hpp"
#include "diastereo/pipeline/plan.hpp"
#include "support/test_support.hpp"

namespace diastereo::pipeline {
namespace {

using nlohmann::json;

Config parse(const json& extra) {
  json doc = {{"images", {"a.tif", "b.tif"}}};
  doc.update(extra);
  return parse_config(doc, "/data/run", "config.json");
}

std::string error_of(const json& extra) {
  return diastereo::test::error_from([&] { parse(extra); }).what();
}

TEST(PointCloudConfig, DefaultIsPlyAndLasIsRead) {
  EXPECT_EQ(parse(json::object()).point_cloud.format, io::CloudFormat::Ply);
  EXPECT_EQ(to_json(parse(json::object()))["point_cloud"], json({{"format", "ply"}}));
  const Config las = parse({{"point_cloud", {{"format", "las"}}}});
  EXPECT_EQ(las.point_cloud.format, io::CloudFormat::Las);
  // The resolved config reads back to the same.
  const json resolved = to_json(las);
  EXPECT_EQ(resolved["point_cloud"]["format"], "las");
  EXPECT_EQ(parse_config(resolved, "/", "resolved").point_cloud.format, io::CloudFormat::Las);
}

TEST(PointCloudConfig, BadValuesAndUnknownKeysAreRefused) {
  const std::string bad = error_of({{"point_cloud", {{"format", "laz"}}}});
  EXPECT_NE(bad.find("/point_cloud/format"), std::string::npos) << bad;
  EXPECT_NE(bad.find("ply or las"), std::string::npos) << bad;
  const std::string unknown = error_of({{"point_cloud", {{"scale", 0.001}}}});
  EXPECT_NE(unknown.find("unknown key /point_cloud/scale"), std::string::npos) << unknown;
  const Error e = diastereo::test::error_from([&] { parse({{"point_cloud", {{"format", 7}}}}); });
  EXPECT_EQ(e.kind(), ErrorKind::Input) << e.what();
}

TEST(PointCloudConfig, TheFormatIsPartOfEveryUnitsFingerprint) {
  const Config ply = parse({{"roi", {{"x", 0}, {"y", 0}, {"w", 64}, {"h", 64}}}});
  Config las = ply;
  las.point_cloud.format = io::CloudFormat::Las;
  const Unit unit{0, 0, 1, {0, 0, 64, 64}, "pairs/00_01/tile_y000000_x000000"};
  const Plan a{ply, {{0, 1}}, {unit}}, b{las, {{0, 1}}, {unit}};
  EXPECT_NE(unit_fingerprint(a, unit), unit_fingerprint(b, unit));
}

}  // namespace
}  // namespace diastereo::pipeline
