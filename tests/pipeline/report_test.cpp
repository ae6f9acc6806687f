// The run report on hand-made output folders (pipeline/report.hpp): every text escaped, nothing
// fetched, one tile shape per unit with its status, missing files and an all-failed run, the
// masks table, and the STAC item against the STAC 1.0 item schema's requirements.

#include "diastereo/pipeline/report.hpp"

#include <gtest/gtest.h>

#include <regex>

#include "diastereo/core/image.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "pipeline/stac_item_check.hpp"
#include "support/test_support.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::ScratchDir;

const io::Provenance kProvenance{"diastereo", "9.9.9 (test)", "diastereo run c.json",
                                 "2024-05-01T10:00:00Z"};
const std::string kNasty = "<script>alert('x')</script> & \"co\"";

json unit_entry(int index, const std::string& status, const json& checks, const json& error) {
  return {{"index", index},
          {"dir", "pairs/00_01/tile_" + std::to_string(index)},
          {"status", status},
          {"error", error},
          {"timings_s", {{"rectify", 1.5}}},
          {"range_source", "survey"},
          {"checks", checks}};
}

// run.json and plan.json of a 4-unit run: ok, retried, failed (with a nasty message), reused.
void write_run(const fs::path& dir, const json& dsm, const json& extra = json::object()) {
  const json images = {
      {{"image", "/data/winter&<a>.tif"}, {"rpc", nullptr}, {"date", "2015-01-21"}},
      {{"image", "/data/summer.tif"}, {"rpc", "/data/summer.rpc"}, {"date", "2015-07-09"}}};
  const json params = {{"images", images}, {"matcher", {{"method", "sgm"}}}};
  json run = io::make_sidecar("run", kProvenance, {{"config", "c.json"}}, params);
  const json retry = {{"first", {{"failures", {"93.0 % of the points lie on the bounds"}}}},
                      {"retry", {{"failures", json::array()}}}};
  run["units"] = {unit_entry(0, "ok", {{"first", json::object()}}, nullptr),
                  unit_entry(1, "ok", retry, nullptr), unit_entry(2, "failed", retry, kNasty),
                  unit_entry(3, "skipped", json::object(), nullptr)};
  run["surveys"] = {{{"pair", {0, 1}}, {"matches_kept", 42}, {"range_source", "survey"}}};
  run["dsm"] = dsm;
  run["pair_agreement"] = nullptr;
  run["merge_error"] = nullptr;
  run["timings_s"] = {
      {"survey", 0.5}, {"stages_summed_over_units", {{"rectify", 6.0}}}, {"total", 9.25}};
  run["peak_memory_mib"] = 123.0;
  run.update(extra);
  io::write_sidecar(dir / "run.json", run);
  json plan = io::make_sidecar("plan", kProvenance, {}, {});
  plan["config"] = params;
  plan["pairs"] = {{0, 1}};
  plan["units"] = json::array();
  for (int i = 0; i < 4; ++i)
    plan["units"].push_back({{"index", i},
                             {"left", 0},
                             {"right", 1},
                             {"tile", {(i % 2) * 50, (i / 2) * 40, 50, 40}},
                             {"dir", "pairs/00_01/tile_" + std::to_string(i)}});
  io::write_sidecar(dir / "plan.json", plan);
  // The reused unit's record from the earlier run: where its range came from.
  fs::create_directories(dir / "pairs/00_01/tile_3");
  json record = io::make_sidecar("unit", kProvenance, {}, {});
  record["status"] = "ok";
  record["range_source"] = "dem";
  record["checks"] = json::object();
  io::write_sidecar(dir / "pairs/00_01/tile_3/unit.json", record);
}

// A 10 x 8 DSM at 0.5 m in UTM 17N (near Jacksonville) with its sidecar and a "quicklook".
void write_dsm(const fs::path& dir, const std::string& format) {
  io::WriteOptions options;
  options.geotransform = {{435000, 0.5, 0, 3350004, 0, -0.5}};
  options.crs = "EPSG:32617";
  options.format = format;
  io::write_raster(dir / "dsm.tif", ImageF(10, 8, 1, 1.f), options);
  json doc = io::make_sidecar("dsm", kProvenance, {}, {});
  doc["grid"] = {{"size", {10, 8}},
                 {"epsg", 32617},
                 {"geotransform", {435000, 0.5, 0, 3350004, 0, -0.5}},
                 {"bounds", {435000, 3350000, 435005, 3350004}}};
  doc["epsg"] = 32617;
  doc["crs"] = "EPSG:32617";
  doc["fusion"] = "none";
  doc["files"] = {{"dsm", "dsm.tif"},
                  {"count", "dsm_count.tif"},
                  {"quicklook", "dsm.png"},
                  {"pair_count", nullptr},
                  {"spread", nullptr}};
  io::write_sidecar(dir / "dsm.json", doc);
  test::write_text(dir / "dsm.png", "Man");  // base64 "TWFu"
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(RunReport, EscapesEveryTextAndFetchesNothing) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  write_dsm(dir.path(), "COG");
  const std::string html = report_html(dir.path());
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;co&quot;"),
            std::string::npos);
  EXPECT_NE(html.find("/data/winter&amp;&lt;a&gt;.tif"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("url(http"), std::string::npos);
  EXPECT_NE(html.find("src=\"data:image/png;base64,TWFu\""), std::string::npos);
}

TEST(RunReport, TileMapHasOneShapePerUnitWithItsStatus) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  write_dsm(dir.path(), "COG");
  const std::string html = report_html(dir.path());
  EXPECT_EQ(count(html, "<svg class=\"tilemap\""), 1u);
  EXPECT_EQ(count(html, "<g class=\"tile "), 4u);
  for (const char* status : {"tile ok", "tile retried", "tile failed", "tile reused"})
    EXPECT_EQ(count(html, std::string("<g class=\"") + status + "\">"), 1u) << status;
  // The failed tile's tooltip and table row both hold its reason; the retried one's its retry.
  EXPECT_EQ(count(html, "failure: &lt;script&gt;"), 1u);
  EXPECT_GE(count(html, "93.0 % of the points lie on the bounds"), 3u);  // 2 tooltips, 2 rows
  EXPECT_NE(html.find("<rect x=\"50\" y=\"40\" width=\"50\" height=\"40\""), std::string::npos);
  EXPECT_NE(html.find("<td>dem</td>"), std::string::npos);  // the reused unit's own record
  EXPECT_NE(html.find("4 units over 1 pair(s): 1 ok, 1 retried, 1 failed, 1 reused, 0 not run."),
            std::string::npos);
}

TEST(RunReport, MasksAsATableOrNone) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  EXPECT_NE(report_html(dir.path()).find("no masks"), std::string::npos);
  const json masks = {{{"image", 0},
                       {"file", "/abs/cloud.geojson"},
                       {"kind", "vector"},
                       {"grow_px", 4},
                       {"excluded_share", 0.12}}};
  write_run(dir.path(), "dsm.tif", {{"masks", masks}});
  const std::string html = report_html(dir.path());
  EXPECT_EQ(html.find("no masks"), std::string::npos);
  for (const char* cell : {"<th>grow_px</th>", "<th>excluded_share</th>", "<td>0.12</td>",
                           "<td>/abs/cloud.geojson</td>"})
    EXPECT_NE(html.find(cell), std::string::npos) << cell;
}

TEST(RunReport, PairOffsetsAndAgreement) {
  ScratchDir dir;
  const json registration = {
      {"offsets",
       {{{"group", 0}, {"offset_m", 0.25}, {"common_cells", 900}, {"registered", true}},
        {{"group", 1}, {"offset_m", -0.75}, {"common_cells", 900}, {"registered", true}}}},
      {"offset_added_m", 0.125},
      {"agreement_before", {{{"pairs", {0, 1}}, {"median_m", 1.0}, {"p90_abs_m", 2.5}}}},
      {"agreement_after", {{{"pairs", {0, 1}}, {"median_m", 0.0}, {"p90_abs_m", 0.625}}}}};
  write_run(dir.path(), "dsm.tif", {{"pair_agreement", registration}});
  const std::string html = report_html(dir.path());
  EXPECT_EQ(html.find("no pair agreement"), std::string::npos);
  for (const char* text : {"<td>-0.75</td>", "Offset added to all: 0.125 m", "<td>2.5</td>",
                           "<td>0.625</td>", "Agreement after registration"})
    EXPECT_NE(html.find(text), std::string::npos) << text;
}

TEST(RunReport, AllFailedRunSaysSoAndHasNoStacItem) {
  ScratchDir dir;
  write_run(dir.path(), nullptr, {{"merge_error", "merge: no unit of the plan is complete"}});
  test::write_text(dir / "dsm.stac.json", "{}");  // from an earlier run
  write_report(dir.path());
  const std::string html = test::read_text(dir / "report.html");
  EXPECT_NE(html.find("No DSM was written</b>: merge: no unit of the plan is complete"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "dsm.stac.json"));
  EXPECT_TRUE(dsm_stac_item(dir.path()).is_null());
}

TEST(RunReport, MissingFilesStillGiveAPage) {
  ScratchDir dir;
  // run.json alone: no plan, no records, no DSM.
  json run = io::make_sidecar("run", kProvenance, {{"config", "c.json"}}, json::object());
  run["units"] = json::array({unit_entry(0, "failed", json::object(), "boom")});
  run["dsm"] = nullptr;
  io::write_sidecar(dir / "run.json", run);
  write_report(dir.path());
  const std::string html = test::read_text(dir / "report.html");
  EXPECT_NE(html.find("<td>boom</td>"), std::string::npos);
  EXPECT_NE(html.find("No DSM was written"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "dsm.stac.json"));
}

TEST(RunReport, AFolderWithoutARunIsAnInputError) {
  ScratchDir dir;
  const Error e = test::error_from([&] { write_report(dir.path()); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
  EXPECT_NE(std::string(e.what()).find("no run.json"), std::string::npos) << e.what();
  EXPECT_FALSE(fs::exists(dir / "report.html"));
}

TEST(RunReport, SameFolderSameBytes) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  write_dsm(dir.path(), "COG");
  write_report(dir.path());
  const std::string html = test::read_text(dir / "report.html");
  const std::string item = test::read_text(dir / "dsm.stac.json");
  write_report(dir.path());
  EXPECT_EQ(test::read_text(dir / "report.html"), html);
  EXPECT_EQ(test::read_text(dir / "dsm.stac.json"), item);
}

TEST(DsmStacItem, MeetsTheStacItemSchemaRequirements) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  write_dsm(dir.path(), "COG");
  write_report(dir.path());
  const json item = json::parse(test::read_text(dir / "dsm.stac.json"));
  const std::vector<std::string> violations = test::stac_item_violations(item);
  EXPECT_TRUE(violations.empty()) << violations.front();
  const json& p = item["properties"];
  EXPECT_TRUE(p["datetime"].is_null());
  EXPECT_EQ(p["start_datetime"], "2015-01-21T00:00:00Z");
  EXPECT_EQ(p["end_datetime"], "2015-07-09T23:59:59Z");
  EXPECT_EQ(p["proj:epsg"], 32617);
  EXPECT_EQ(p["proj:shape"], json({8, 10}));  // rows, columns
  EXPECT_EQ(p["proj:transform"], json({0.5, 0, 435000, 0, -0.5, 3350004}));
  EXPECT_EQ(p["processing:software"], json({{"diastereo", "9.9.9 (test)"}}));
  EXPECT_EQ(p["diastereo:inputs"][1]["rpc"], "/data/summer.rpc");
  // Near Jacksonville: UTM 17N easting 435 km is west of the zone's −81° meridian.
  EXPECT_NEAR(item["bbox"][0].get<double>(), -81.68, 0.02);
  EXPECT_NEAR(item["bbox"][1].get<double>(), 30.28, 0.02);
  // The assets that exist, with relative hrefs; the count raster was not written.
  EXPECT_EQ(item["assets"]["dsm"]["href"], "./dsm.tif");
  EXPECT_EQ(item["assets"]["dsm"]["type"],
            "image/tiff; application=geotiff; profile=cloud-optimized");
  EXPECT_EQ(item["assets"]["quicklook"]["roles"], json::array({"overview"}));
  EXPECT_FALSE(item["assets"].contains("count"));
  EXPECT_EQ(item["links"].size(), 2u);  // run.json, report.html
}

TEST(DsmStacItem, APlainGeoTiffIsNotAnnouncedAsACog) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  write_dsm(dir.path(), "GTiff");
  EXPECT_EQ(dsm_stac_item(dir.path())["assets"]["dsm"]["type"], "image/tiff; application=geotiff");
}

// The checker itself finds what breaks the schema (else the test above could not fail).
TEST(DsmStacItem, TheSchemaChecksCatchBrokenItems) {
  ScratchDir dir;
  write_run(dir.path(), "dsm.tif");
  write_dsm(dir.path(), "COG");
  const json good = dsm_stac_item(dir.path());
  ASSERT_TRUE(test::stac_item_violations(good).empty());
  const auto broken = [&](const std::function<void(json&)>& change) {
    json item = good;
    change(item);
    return !test::stac_item_violations(item).empty();
  };
  EXPECT_TRUE(broken([](json& i) { i.erase("links"); }));
  EXPECT_TRUE(broken([](json& i) { i["stac_version"] = "0.9.0"; }));
  EXPECT_TRUE(broken([](json& i) { i["properties"].erase("start_datetime"); }));
  EXPECT_TRUE(broken([](json& i) { i["properties"]["datetime"] = "2015-01-21"; }));
  EXPECT_TRUE(broken([](json& i) { i["properties"]["proj:shape"] = {8}; }));
  EXPECT_TRUE(broken([](json& i) { i["properties"]["proj:epsg"] = "32617"; }));
  EXPECT_TRUE(broken([](json& i) { i["stac_extensions"] = json::array(); }));
  EXPECT_TRUE(broken([](json& i) { i["assets"]["dsm"].erase("href"); }));
  EXPECT_TRUE(broken([](json& i) { i["geometry"]["coordinates"][0].erase(4); }));
  EXPECT_TRUE(broken([](json& i) { i["bbox"][2] = -90.0; }));
  EXPECT_TRUE(broken([](json& i) { i["properties"]["processing:software"] = {{"diastereo", 1}}; }));
}

}  // namespace
}  // namespace diastereo::pipeline
