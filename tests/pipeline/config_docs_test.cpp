// docs/config.md lists the defaults the code has: every literal default of its key table (a
// number, true/false, null, a list, or a `name`) must equal the resolved default config's value.
// Prose defaults ("UTM of the ROI centre", "none") are not compared.

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "diastereo/pipeline/config.hpp"

namespace diastereo::pipeline {
namespace {

using nlohmann::json;

std::string read_docs() {
  std::ifstream in(std::string(DIASTEREO_SOURCE_DIR) + "/docs/config.md");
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

}  // namespace
}  // namespace diastereo::pipeline
