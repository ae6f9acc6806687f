// Every option table (io/options.hpp) is held to the docs: each config row has its line in
// docs/config.md's key table, and each command-line row's flag is in its tool's page, so that an
// option added to a table without its docs fails here. The defaults themselves are compared by
// config_docs_test.cpp.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "diastereo/bundle/options.hpp"
#include "diastereo/dsm/options.hpp"
#include "diastereo/match/options.hpp"
#include "diastereo/pipeline/config.hpp"
#include "diastereo/rectify/options.hpp"
#include "diastereo/stereo/options.hpp"
#include "diastereo/triangulate/options.hpp"

namespace diastereo::pipeline {
namespace {

std::string read_docs(const std::string& name) {
  std::ifstream in(std::string(DIASTEREO_SOURCE_DIR) + "/docs/" + name);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// "section.key" for every key of docs/config.md's key table (a row's later keys take the
// section of its first).
std::set<std::string> documented_config_keys() {
  const std::string docs = read_docs("config.md");
  std::set<std::string> keys;
  static const std::regex row("^\\| (`[^|]+`) \\|", std::regex::multiline);
  static const std::regex key("`([a-z0-9_.]+)`");
  for (auto it = std::sregex_iterator(docs.begin(), docs.end(), row); it != std::sregex_iterator();
       ++it) {
    const std::string cell = (*it)[1].str();
    std::string section;
    for (auto k = std::sregex_iterator(cell.begin(), cell.end(), key); k != std::sregex_iterator();
         ++k) {
      std::string name = (*k)[1].str();
      if (const std::size_t dot = name.find('.'); dot != std::string::npos) {
        section = name.substr(0, dot + 1);
        name = name.substr(dot + 1);
      }
      keys.insert(section + name);
    }
  }
  return keys;
}

template <class O>
void expect_config_rows_documented(const io::OptionTable<O>& table, const std::string& section,
                                   const std::set<std::string>& documented) {
  int rows = 0;
  for (const auto& row : table.rows()) {
    if (!row.spec.in_config) continue;
    ++rows;
    const std::string key = section.empty() ? row.spec.key : section + "." + row.spec.key;
    EXPECT_TRUE(documented.count(key)) << "docs/config.md has no row for `" << key << "`";
  }
  EXPECT_GT(rows, 0) << section;
}

template <class O>
void expect_flags_documented(const io::OptionTable<O>& table, const std::string& page) {
  const std::string docs = read_docs(page);
  ASSERT_FALSE(docs.empty()) << page;
  for (const auto& row : table.rows()) {
    if (!row.spec.on_command_line) continue;
    const std::string flag = row.spec.flag();
    // A true/false option may be documented by the flag that changes its default.
    const std::string pattern = row.spec.type == io::OptionType::Bool
                                    ? "--(no-)?" + flag.substr(2) + "(?![a-z0-9-])"
                                    : flag + "(?![a-z0-9-])";
    EXPECT_TRUE(std::regex_search(docs, std::regex(pattern)))
        << "docs/" << page << " does not name " << flag;
  }
}

TEST(OptionDocs, EveryConfigRowHasItsLineInConfigMd) {
  const std::set<std::string> documented = documented_config_keys();
  ASSERT_GT(documented.size(), 40u);
  expect_config_rows_documented(config_options(), "", documented);
  expect_config_rows_documented(tiles_options(), "tiles", documented);
  expect_config_rows_documented(point_cloud_options(), "point_cloud", documented);
  expect_config_rows_documented(rectify::rectify_options(), "rectification", documented);
  expect_config_rows_documented(stereo::sgm_options(), "matcher", documented);
  expect_config_rows_documented(stereo::monster_options(), "matcher", documented);
  expect_config_rows_documented(triangulate::triangulate_options(), "triangulation", documented);
  expect_config_rows_documented(dsm::rasterize_options(), "dsm", documented);
}

TEST(OptionDocs, EveryFlagOfATableIsInItsToolsPage) {
  expect_flags_documented(rectify::rectify_options(), "rpc-rectify.md");
  expect_flags_documented(stereo::sgm_options(), "sgm-match.md");
  expect_flags_documented(triangulate::triangulate_options(), "triangulate.md");
  expect_flags_documented(dsm::rasterize_options(), "rasterize-dsm.md");
  expect_flags_documented(match::match_options(), "lightglue-match.md");
  expect_flags_documented(match::pair_screen_options(), "pair-classify.md");
  expect_flags_documented(bundle::bundle_options(), "bundle-adjust.md");
  expect_flags_documented(stereo::monster_options(), "monster-infer.md");
}

// The one spelling: a key is a JSON name and its flag is derived from it; no two rows of a
// table share a key or a flag, and each row that can be refused says what it must be.
template <class O>
void expect_well_formed(const io::OptionTable<O>& table) {
  std::set<std::string> keys, flags;
  for (const auto& row : table.rows()) {
    EXPECT_TRUE(std::regex_match(row.spec.key, std::regex("[a-z][a-z0-9_]*"))) << row.spec.key;
    EXPECT_TRUE(keys.insert(row.spec.key).second) << "two rows named " << row.spec.key;
    EXPECT_TRUE(flags.insert(row.spec.flag()).second) << row.spec.flag();
    for (const std::string& former : row.spec.former_flags)
      EXPECT_TRUE(flags.insert(former).second) << former;
    EXPECT_FALSE(row.spec.help.empty()) << row.spec.key;
  }
}

TEST(OptionDocs, TablesHaveOneSpellingPerOption) {
  expect_well_formed(config_options());
  expect_well_formed(tiles_options());
  expect_well_formed(point_cloud_options());
  expect_well_formed(rectify::rectify_options());
  expect_well_formed(stereo::sgm_options());
  expect_well_formed(stereo::monster_options());
  expect_well_formed(triangulate::triangulate_options());
  expect_well_formed(dsm::rasterize_options());
  expect_well_formed(match::match_options());
  expect_well_formed(match::pair_screen_options());
  expect_well_formed(bundle::bundle_options());
}

}  // namespace
}  // namespace diastereo::pipeline
