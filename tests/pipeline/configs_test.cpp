// Every config of configs/ loads: the starting points the README offers stay valid as keys are
// added, renamed or checked more strictly.

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <set>

#include "diastereo/pipeline/config.hpp"
#include "support/test_support.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;

// Every config file loads, and the README's table lists exactly the files there are.
TEST(Configs, EveryShippedConfigLoads) {
  const fs::path dir = fs::path(DIASTEREO_SOURCE_DIR) / "configs";
  std::set<std::string> loaded;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    try {
      const Config c = read_config(e.path());
      EXPECT_GE(c.images.size(), 2u);
      to_json(c);
      loaded.insert(e.path().filename().string());
    } catch (const Error& error) {
      ADD_FAILURE() << error.what();
    }
  }
  std::set<std::string> listed;
  const std::string readme = test::read_text(dir / "README.md");
  const std::regex link(R"(\]\(([^()/]+\.json)\))");
  for (auto m = std::sregex_iterator(readme.begin(), readme.end(), link);
       m != std::sregex_iterator(); ++m)
    listed.insert((*m)[1].str());
  EXPECT_GE(loaded.size(), 5u);
  EXPECT_EQ(loaded, listed) << "configs/README.md must list every config file, and only those";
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
