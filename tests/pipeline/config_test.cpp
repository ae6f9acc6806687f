// The pipeline config and plan: strict keys, defaults, paths relative to the config file, the
// pair selections and s2p's tiling rule.

#include "diastereo/pipeline/config.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/plan.hpp"
#include "diastereo/pipeline/survey.hpp"
#include "support/test_support.hpp"

namespace diastereo::pipeline {
namespace {

using nlohmann::json;

Config parse(const json& doc) {
  return parse_config(doc, "/data/run", "config.json");
}

std::string error_of(const json& doc) {
  return diastereo::test::error_from([&] { parse(doc); }).what();
}

TEST(PipelineConfig, DefaultsAndRelativePaths) {
  const Config c = parse({{"images", {"a.tif", {{"image", "/abs/b.tif"}, {"rpc", "b.json"}}}}});
  ASSERT_EQ(c.images.size(), 2u);
  EXPECT_EQ(c.images[0].image, "/data/run/a.tif");
  EXPECT_EQ(c.images[1].image, "/abs/b.tif");
  EXPECT_EQ(c.images[1].rpc, "/data/run/b.json");
  EXPECT_EQ(c.output, "/data/run/out");
  EXPECT_EQ(c.pairs, "reference");
  EXPECT_EQ(c.matcher.method, "sgm");
  EXPECT_EQ(c.dsm.raster.accumulate.aggregation, dsm::Aggregation::Mean);
  EXPECT_DOUBLE_EQ(c.dsm.raster.resolution, 0.5);
  EXPECT_FALSE(c.roi.has_value());
}

TEST(PipelineConfig, ResolvedConfigReadsBackTheSame) {
  const Config c = parse({{"images", {"a.tif", "b.tif", "c.tif"}},
                          {"roi", {{"x", 10}, {"y", 20}, {"w", 300}, {"h", 200}}},
                          {"pairs", {{0, 2}, {1, 2}}},
                          {"triangulation", {{"filter_3d", {5, 50}}, {"border_trim", 8}}},
                          {"dsm", {{"aggregation", "mean"}, {"bounds", {1, 2, 3, 4}}}}});
  const json once = to_json(c);
  const json twice = to_json(parse_config(once, "/elsewhere", "resolved.json"));
  EXPECT_EQ(once, twice);
  EXPECT_EQ(once["pairs"], json({{0, 2}, {1, 2}}));
  EXPECT_EQ(once["triangulation"]["filter_3d"], json({5.0, 50}));
}

// Bundle adjustment is on by default for three images or more, and for two with a DEM to
// anchor them; `false` turns it off. The DEM keys are checked at load.
TEST(PipelineConfig, BundleAdjustmentAndDemDefaults) {
  EXPECT_FALSE(parse({{"images", {"a", "b"}}}).bundle_adjust_on());
  EXPECT_TRUE(parse({{"images", {"a", "b", "c"}}}).bundle_adjust_on());
  EXPECT_FALSE(parse({{"images", {"a", "b", "c"}}, {"bundle_adjust", false}}).bundle_adjust_on());
  const Config dem = parse({{"images", {"a", "b"}}, {"dem", "dem.tif"}});
  EXPECT_TRUE(dem.bundle_adjust_on());
  EXPECT_TRUE(dem.dem_anchoring);
  EXPECT_DOUBLE_EQ(dem.dem_tolerance(), 6);  // 3 σ of the default 2 m
  EXPECT_EQ(dem.dem.file, "/data/run/dem.tif");
  EXPECT_FALSE(parse({{"images", {"a", "b"}}, {"dem", "d.tif"}, {"dem_anchoring", false}})
                   .bundle_adjust_on());  // nothing to anchor: two images stay as they are
  const Config egm = parse({{"images", {"a", "b"}},
                            {"dem", "d.tif"},
                            {"dem_vertical", "egm96"},
                            {"dem_tolerance_m", 1.5}});
  EXPECT_EQ(egm.dem.vertical, "egm96");
  EXPECT_DOUBLE_EQ(egm.dem_tolerance(), 1.5);
  const json resolved = to_json(egm);
  EXPECT_EQ(resolved["bundle_adjust"], true);
  EXPECT_EQ(to_json(parse_config(resolved, "/x", "resolved.json")), resolved);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"dem", "d.tif"}, {"dem_vertical", "egm84"}})
                .find("/dem_vertical: expected ellipsoid, egm96, egm2008 or a PROJ grid file"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"dem_tolerance_m", 3}}).find("/dem"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"dem", "d.tif"}, {"dem_sigma_m", -1}})
                .find("/dem_sigma_m"),
            std::string::npos);
}

// Two images of different dates and no DEM: each carries its own pointing error, and nothing
// checks the heights; a run says so.
TEST(PipelineConfig, TwoDatesWithoutADemAreWarnedOf) {
  auto two = [](const char* a, const char* b) {
    return json{{"images", {{{"image", "a.tif"}, {"date", a}}, {{"image", "b.tif"}, {"date", b}}}}};
  };
  const std::string w = unchecked_heights_warning(parse(two("2015-01-10", "2015-05-05")));
  EXPECT_NE(w.find("absolute heights unchecked"), std::string::npos) << w;
  EXPECT_NE(w.find("115 days"), std::string::npos) << w;
  EXPECT_EQ(unchecked_heights_warning(parse(two("2013-06-29", "2013-06-30"))), "");  // a day
  json with_dem = two("2015-01-10", "2015-05-05");
  with_dem["dem"] = "dem.tif";
  EXPECT_EQ(unchecked_heights_warning(parse(with_dem)), "");
  EXPECT_EQ(unchecked_heights_warning(parse({{"images", {"a.tif", "b.tif"}}})), "");  // no dates
}

TEST(PipelineConfig, RefusesWhatItDoesNotKnow) {
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"tile", 3}}).find("unknown key /tile"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"dsm", {{"resolutoin", 1}}}})
                .find("unknown key /dsm/resolutoin"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a"}}}).find("at least 2"), std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"dsm", {{"resolution", "fine"}}}})
                .find("/dsm/resolution must be a number"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"pairs", {{0, 0}}}}).find("two different"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}}, {"matcher", {{"method", "monster"}}}})
                .find("/matcher/model"),
            std::string::npos);
  EXPECT_NE(error_of({{"images", {"a", "b"}},
                      {"triangulation", {{"border_trim", 64}}},
                      {"tiles", {{"margin", 32}}}})
                .find("border_trim"),
            std::string::npos);
  const Error e = diastereo::test::error_from([] { parse({{"images", {"a", "b"}}, {"x", 1}}); });
  EXPECT_EQ(e.kind(), ErrorKind::Input);
}

// The SGM options are the stage's own struct, checked by the stage when the config is loaded
// (not when a unit first reaches its match step).
TEST(PipelineConfig, SgmOptionsAreTheStagesAndCheckedAtLoad) {
  const Config c = parse({{"images", {"a", "b"}}, {"matcher", {{"p1", 10}, {"census", {7, 7}}}}});
  EXPECT_EQ(c.matcher.sgm.p1, 10);
  EXPECT_EQ(c.matcher.sgm.p2, stereo::SgmOptions{}.p2);  // the defaults are the stage's
  EXPECT_EQ(c.matcher.sgm.census.width, 7);
  for (const nlohmann::json& bad :
       {nlohmann::json{{"p1", 40}, {"p2", 32}}, nlohmann::json{{"paths", 3}},
        nlohmann::json{{"census", {4, 5}}}}) {
    const Error e = diastereo::test::error_from([&] {
      parse({{"images", {"a", "b"}}, {"matcher", bad}});
    });
    EXPECT_EQ(e.kind(), ErrorKind::Input) << bad;
    EXPECT_NE(std::string(e.what()).find("/matcher"), std::string::npos) << e.what();
  }
}

// Names whose list a stage owns are checked by that stage's parser: the config error names the
// key (Input) and the stage's accepted values.
TEST(PipelineConfig, NamesAreCheckedByTheStageThatOwnsThem) {
  const auto error = [](const char* section, const char* key, const char* value) {
    const nlohmann::json doc = {{"images", {"a", "b"}}, {section, {{key, value}}}};
    const Error e = diastereo::test::error_from([&] { parse(doc); });
    EXPECT_EQ(e.kind(), ErrorKind::Input);
    return std::string(e.what());
  };
  const std::string m = error("rectification", "matcher", "orb");
  EXPECT_NE(m.find("/rectification/matcher"), std::string::npos) << m;
  EXPECT_NE(m.find("sift, akaze or disk-lightglue"), std::string::npos) << m;
  EXPECT_NE(error("rectification", "warp", "nearest").find("/rectification/warp"),
            std::string::npos);
  const std::string a = error("dsm", "aggregation", "mode");
  EXPECT_NE(a.find("/dsm/aggregation"), std::string::npos) << a;
  EXPECT_NE(a.find("median"), std::string::npos) << a;
  EXPECT_NE(error("dsm", "fusion", "mean").find("/dsm/fusion"), std::string::npos);
  EXPECT_NO_THROW(parse({{"images", {"a", "b"}},
                         {"rectification", {{"matcher", "disk-lightglue"}, {"warp", "paper"}}},
                         {"dsm", {{"aggregation", "median"}, {"fusion", "none"}}}}));
}

// Each stage's own keys (its option table, options.hpp) are checked at load and reported at their
// pointer.
TEST(PipelineConfig, StagesCheckTheirOwnKeysAtLoad) {
  const auto error_at = [](const char* section, json keys) {
    return error_of({{"images", {"a", "b"}}, {section, std::move(keys)}});
  };
  EXPECT_NE(error_at("dsm", {{"bounds", {5, 0, 1, 1}}}).find("/dsm/bounds must be"),
            std::string::npos);
  EXPECT_NE(error_at("dsm", {{"fill_holes", -1}}).find("/dsm/fill_holes must be"),
            std::string::npos);
  EXPECT_NE(error_at("rectification", {{"quantile", 0.7}}).find("/rectification/quantile"),
            std::string::npos);
  EXPECT_NE(error_at("rectification", {{"row_band_px", -1}}).find("/rectification/row_band_px"),
            std::string::npos);
  EXPECT_NE(error_at("triangulation", {{"filter_3d", {0, 4}}}).find("/triangulation/filter_3d"),
            std::string::npos);
  EXPECT_NE(error_at("matcher", {{"census", {4, 5}}}).find("/matcher/census must be odd sizes"),
            std::string::npos);
  // A check across keys is reported at the section, naming the keys.
  EXPECT_NE(error_at("matcher", {{"p1", 40}, {"p2", 30}}).find("p1 <= p2"), std::string::npos);
  // Numbers beyond an int are refused, not cast (undefined for 1e18) or wrapped into a valid
  // looking value (2^32 + 8 paths would wrap to 8): found by the config fuzzer.
  EXPECT_NE(error_at("matcher", {{"census", {5, 1111111111111111115ll}}})
                .find("/matcher/census must be a list of 2 integers"),
            std::string::npos);
  EXPECT_NE(error_at("matcher", {{"census", {5.5, 5}}}).find("/matcher/census must be"),
            std::string::npos);
  EXPECT_NE(
      error_at("matcher", {{"paths", 4294967304ll}}).find("/matcher/paths must be an integer"),
      std::string::npos);
  EXPECT_NE(error_at("tiles", {{"size", -4294966784ll}}).find("/tiles/size must be an integer"),
            std::string::npos);
  EXPECT_NE(error_at("triangulation", {{"filter_3d", {5, 1e18}}}).find("/triangulation/filter_3d"),
            std::string::npos);
  EXPECT_NE(error_at("triangulation", {{"filter_3d", {5, 2.5}}}).find("/triangulation/filter_3d"),
            std::string::npos);
  EXPECT_NE(error_at("dsm", {{"sigma", -1}}).find("/dsm/sigma must be positive"),
            std::string::npos);
  // The stage's values land in its own struct, which the unit's job copies.
  const Config c = parse(
      {{"images", {"a.tif", "b.tif"}},
       {"rectification", {{"margin_px", 12}, {"matcher", "akaze"}}},
       {"matcher", {{"device", "cpu"}}},
       {"dsm", {{"epsg", 32631}, {"fusion", "none"}, {"bounds", {0, 1, 2, 3}}, {"sigma", 0.7}}}});
  EXPECT_EQ(c.dsm.raster.accumulate.sigma, 0.7);
  EXPECT_TRUE(std::isinf(parse({{"images", {"a", "b"}}}).dsm.raster.accumulate.sigma));
  EXPECT_EQ(to_json(c)["dsm"]["sigma"], 0.7);
  EXPECT_EQ(c.rectification.options.margin_px, 12);
  EXPECT_EQ(c.rectification.matcher, "akaze");
  EXPECT_EQ(c.matcher.monster.device, "cpu");
  EXPECT_EQ(c.dsm.raster.t_srs_epsg, 32631);
  EXPECT_EQ(c.dsm.raster.fusion.method, dsm::Fusion::None);
  ASSERT_TRUE(c.dsm.raster.bounds.has_value());
  EXPECT_EQ(c.dsm.raster.bounds->y_max, 3);
  EXPECT_EQ(parse({{"images", {"a", "b"}}}).dsm.raster.fusion.method, dsm::Fusion::Median);
}

TEST(PipelineConfig, PairSelections) {
  Config c = parse({{"images", {"a", "b", "c"}}});
  EXPECT_EQ(select_pairs(c), (std::vector<std::array<int, 2>>{{0, 1}, {0, 2}}));
  c.pairs = "all";
  EXPECT_EQ(select_pairs(c), (std::vector<std::array<int, 2>>{{0, 1}, {0, 2}, {1, 2}}));
  c.images[0].date = "2019-01-05";
  c.images[1].date = "2018-01-20";  // 15 days apart in the season: synchronic
  c.images[2].date = "2019-07-01";
  c.pairs = "synchronic";
  EXPECT_EQ(select_pairs(c), (std::vector<std::array<int, 2>>{{0, 1}}));
  c.pairs = "diachronic";
  EXPECT_EQ(select_pairs(c), (std::vector<std::array<int, 2>>{{0, 2}, {1, 2}}));
}

// docs/design/s2p-behaviour.md §1.2: 700 px with tile size 300 gives round(2.33) = 2 tiles of 350.
TEST(PipelineConfig, TilingFollowsS2p) {
  const std::vector<Tile> tiles = tile_region({150, 150, 700, 700}, 300);
  ASSERT_EQ(tiles.size(), 4u);
  EXPECT_EQ(tiles[0].x, 150);
  EXPECT_EQ(tiles[0].w, 350);
  EXPECT_EQ(tiles[1].x, 500);
  EXPECT_EQ(tiles[1].w, 350);
  EXPECT_EQ(tiles[3].y, 500);
  const std::vector<Tile> uneven = tile_region({0, 0, 1000, 100}, 300);  // 3 tiles: 334, 334, 332
  ASSERT_EQ(uneven.size(), 3u);
  EXPECT_EQ(uneven[2].x, 668);
  EXPECT_EQ(uneven[2].w, 332);
  EXPECT_EQ(tile_region({0, 0, 100, 100}, 512).size(), 1u);
}

}  // namespace
}  // namespace diastereo::pipeline
