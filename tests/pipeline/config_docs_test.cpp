// docs/config.md lists the defaults the code has: every literal default of its key table (a
// number, true/false, null, a list, or a `name`) must equal the resolved default config's value.
// Prose defaults ("UTM of the ROI centre", "none") are not compared. The other documents that
// quote a default or the stage list (docs/sgm-match.md, docs/diastereo.md) are held to the code
// the same way, so that a default or a stage changes in one place.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "diastereo/pipeline/config.hpp"
#include "diastereo/pipeline/diastereo.hpp"
#include "diastereo/stereo/sgm.hpp"

namespace diastereo::pipeline {
namespace {

using nlohmann::json;

std::string read_docs(const std::string& name = "config.md") {
  std::ifstream in(std::string(DIASTEREO_SOURCE_DIR) + "/docs/" + name);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Splits "8, false, [5, 5], 8" at the commas outside brackets.
std::vector<std::string> split_top_level(const std::string& cell) {
  std::vector<std::string> parts;
  std::string current;
  int depth = 0;
  for (const char c : cell) {
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (c == ',' && depth == 0) {
      parts.push_back(current);
      current.clear();
    } else {
      current += c;
    }
  }
  parts.push_back(current);
  for (std::string& p : parts) p = std::regex_replace(p, std::regex("^\\s+|\\s+$"), "");
  return parts;
}

// A literal default, or nothing for prose.
std::optional<json> literal(const std::string& text) {
  static const std::regex name("^`([a-z0-9_-]+)`$");
  std::smatch m;
  if (std::regex_match(text, m, name)) return json(m[1].str());
  try {
    return json::parse(text);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

TEST(ConfigDocs, TheKeyTableGivesTheCodesDefaults) {
  const std::string docs = read_docs();
  ASSERT_FALSE(docs.empty()) << "docs/config.md not found under " << DIASTEREO_SOURCE_DIR;
  const json defaults = to_json(parse_config({{"images", {"a.tif", "b.tif"}}}, "/", "test"));
  static const std::regex row("^\\| (`[^|]+`) \\| ([^|]+) \\|", std::regex::multiline);
  int compared = 0;
  for (auto it = std::sregex_iterator(docs.begin(), docs.end(), row); it != std::sregex_iterator();
       ++it) {
    const std::vector<std::string> keys = split_top_level((*it)[1].str());
    const std::vector<std::string> values = split_top_level((*it)[2].str());
    if (keys.size() != values.size()) continue;  // a prose default for several keys
    std::string section;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      std::string key = std::regex_replace(keys[i], std::regex("`"), "");
      if (const std::size_t dot = key.find('.'); dot != std::string::npos) {
        section = key.substr(0, dot);
        key = key.substr(dot + 1);
      }
      const json* node = section.empty() ? &defaults : &defaults[section];
      if (!node->is_object() || !node->contains(key)) continue;  // prose-named rows
      const std::optional<json> documented = literal(values[i]);
      if (!documented) continue;
      const json& actual = node->at(key);
      const bool same = documented->is_number() && actual.is_number()
                            ? documented->get<double>() == actual.get<double>()
                            : *documented == actual;
      EXPECT_TRUE(same) << "docs/config.md: " << (section.empty() ? "" : section + ".") << key
                        << " documented " << *documented << ", the code has " << actual;
      ++compared;
    }
  }
  EXPECT_GT(compared, 25) << "the key table was not read";
}

// The synopsis of docs/sgm-match.md quotes the penalties' and MGM's defaults.
TEST(ConfigDocs, SgmMatchSynopsisGivesTheStagesDefaults) {
  const std::string docs = read_docs("sgm-match.md");
  ASSERT_FALSE(docs.empty());
  const stereo::SgmOptions defaults;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(docs, m, std::regex("\\[--p1 ([0-9.]+)\\] \\[--p2 ([0-9.]+)\\]")));
  EXPECT_EQ(std::stod(m[1].str()), defaults.p1);
  EXPECT_EQ(std::stod(m[2].str()), defaults.p2);
  ASSERT_TRUE(std::regex_search(docs, m, std::regex("\\[--mgm-neighbours ([0-9]+)\\]")));
  EXPECT_EQ(std::stoi(m[1].str()), defaults.mgm_neighbours);
}

// docs/diastereo.md's synopsis lists the stages --from accepts, in run order.
TEST(ConfigDocs, DriverSynopsisListsTheStages) {
  const std::string docs = read_docs("diastereo.md");
  ASSERT_FALSE(docs.empty());
  std::string listed;
  for (const std::string& name : stage_names()) listed += (listed.empty() ? "" : "|") + name;
  EXPECT_NE(docs.find("[--from " + listed + "]"), std::string::npos)
      << "docs/diastereo.md should show [--from " << listed << "]";
}

}  // namespace
}  // namespace diastereo::pipeline
