// Every config of configs/ loads: the starting points the README offers stay valid as keys are
// added, renamed or checked more strictly.

#include <gtest/gtest.h>

#include <filesystem>

#include "diastereo/pipeline/config.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;

TEST(Configs, EveryShippedConfigLoads) {
  const fs::path dir = fs::path(DIASTEREO_SOURCE_DIR) / "configs";
  int loaded = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    try {
      const Config c = read_config(e.path());
      EXPECT_GE(c.images.size(), 2u);
      to_json(c);
      ++loaded;
    } catch (const Error& error) {
      ADD_FAILURE() << error.what();
    }
  }
  EXPECT_EQ(loaded, 4);  // the four the README lists
}

TEST(Configs, ThePaperConfigHasThePapersSettings) {
  const Config c = read_config(fs::path(DIASTEREO_SOURCE_DIR) / "configs" / "dfc2019_paper.json");
  EXPECT_EQ(c.matcher.method, "monster");
  EXPECT_EQ(c.dsm.raster.accumulate.aggregation, dsm::Aggregation::Max);
  EXPECT_EQ(c.triangulation.options.border_trim, 32);
  EXPECT_EQ(c.tiles.size, 1024);
  EXPECT_FALSE(c.dsm.raster.like.empty());
}

}  // namespace
}  // namespace diastereo::pipeline
