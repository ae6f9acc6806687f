// The option table (io/options.hpp): one row gives the config's reader and writer, the params
// and the checks, and a value is refused with what it must be, at its key.

#include "diastereo/io/options.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace diastereo::io {
namespace {

using nlohmann::json;

enum class Colour { Red, Green };

const NameTable<Colour>& colour_names() {
  static const NameTable<Colour> names("colour", {{Colour::Red, "red"}, {Colour::Green, "green"}});
  return names;
}

struct Settings {
  int count = 3;
  double scale = 0.5;
  bool fast = false;
  std::optional<bool> fix;
  Colour colour = Colour::Red;
  std::filesystem::path model;
  std::string hidden = "x";
  std::string format = "GTiff";
};

const OptionTable<Settings>& settings_table() {
  static const OptionTable<Settings> table = [] {
    OptionTable<Settings> t;
    t.field(
        {.key = "count", .help = "How many", .expected = "from 1 to 9"},
        [](auto& s) -> auto& { return s.count; }, [](int n) { return n >= 1 && n <= 9; });
    t.field(
        {.key = "scale", .help = "How much", .expected = "positive"},
        [](auto& s) -> auto& { return s.scale; }, [](double v) { return v > 0; });
    t.field(
        {.key = "fast", .help = "Quickly"}, [](auto& s) -> auto& { return s.fast; });
    t.field(
        {.key = "fix", .help = "Fix (null: the rule)"}, [](auto& s) -> auto& { return s.fix; });
    t.name(
        {.key = "colour", .help = "Which"}, [](auto& s) -> auto& { return s.colour; },
        colour_names());
    t.field(
        {.key = "model", .help = "A file"}, [](auto& s) -> auto& { return s.model; });
    t.field(
        {.key = "format", .help = "A driver", .names = {"GTiff", "COG"}},
        [](auto& s) -> auto& { return s.format; });
    t.field(
        {.key = "hidden", .help = "Not in a config", .in_config = false},
        [](auto& s) -> auto& { return s.hidden; });
    t.check([](const Settings& s) {
      if (s.fast && s.count > 5) throw_usage_error("fast needs count <= 5, got ", s.count);
    });
    return t;
  }();
  return table;
}

Settings read(const json& doc, const std::string& base = "/base") {
  static const std::string source = "test.json";
  Settings s;
  JsonSection section(doc, "/stage", source);
  settings_table().read(section, s, base);
  section.check_no_unknown_keys();
  return s;
}

std::string read_error(const json& doc) {
  return test::error_from([&] { read(doc); }).what();
}

TEST(OptionTable, ReadsTheKeysPresentAndKeepsTheDefaultsOfTheOthers) {
  const Settings s = read({{"count", 7}, {"colour", "green"}, {"fix", false}, {"model", "m.pt"}});
  EXPECT_EQ(s.count, 7);
  EXPECT_EQ(s.scale, 0.5);
  EXPECT_EQ(s.colour, Colour::Green);
  ASSERT_TRUE(s.fix.has_value());
  EXPECT_FALSE(*s.fix);
  EXPECT_EQ(s.model, std::filesystem::path("/base/m.pt"));  // relative to the config
  EXPECT_FALSE(read({{"fix", nullptr}}).fix.has_value());   // null is a value of its own
}

TEST(OptionTable, RefusesAValueAtItsKeyWithWhatItMustBe) {
  EXPECT_EQ(read_error({{"count", 12}}), "test.json: /stage/count must be from 1 to 9");
  EXPECT_EQ(read_error({{"count", 2.5}}), "test.json: /stage/count must be an integer");
  EXPECT_EQ(read_error({{"count", 1e12}}), "test.json: /stage/count must be an integer");
  EXPECT_EQ(read_error({{"scale", "big"}}), "test.json: /stage/scale must be a number");
  EXPECT_EQ(read_error({{"fast", 1}}), "test.json: /stage/fast must be true or false");
  EXPECT_EQ(read_error({{"colour", "blue"}}), "test.json: /stage/colour must be red or green");
  EXPECT_NE(read_error({{"fast", true}, {"count", 7}}).find("fast needs count <= 5"),
            std::string::npos);
  // A key the config does not hold is unknown there, even when the table has a row for it.
  EXPECT_NE(read_error({{"hidden", "y"}}).find("unknown key /stage/hidden"), std::string::npos);
}

TEST(OptionTable, WritesWhatItReadsAndTheParamsHoldEveryRow) {
  Settings s;
  s.count = 4, s.fix = true, s.colour = Colour::Green, s.model = "/m.pt";
  json section = json::object();
  settings_table().write(s, section);
  EXPECT_FALSE(section.contains("hidden"));
  const Settings back = read(section);
  EXPECT_EQ(back.count, 4);
  EXPECT_EQ(back.fix, std::optional<bool>(true));
  EXPECT_EQ(back.colour, Colour::Green);
  EXPECT_EQ(back.model, std::filesystem::path("/m.pt"));
  const json params = settings_table().params(s);
  EXPECT_EQ(params["hidden"], "x");
  EXPECT_EQ(params["colour"], "green");
  EXPECT_TRUE(settings_table().params(Settings{})["model"].is_null());
}

TEST(OptionTable, ValidateChecksOptionsSetInCodeAndNamesTheKey) {
  Settings s;
  EXPECT_NO_THROW(settings_table().validate(s));
  // A string with names is held to them whoever set it, and the refusal lists them.
  s.format = "PNG";
  EXPECT_EQ(std::string(test::error_from([&] { settings_table().validate(s); }).what()),
            "format must be GTiff or COG, got \"PNG\"");
  EXPECT_EQ(read_error({{"format", "PNG"}}), "test.json: /stage/format must be GTiff or COG");
  s.format = "COG";
  s.scale = -1;
  const Error e = test::error_from([&] { settings_table().validate(s); });
  EXPECT_EQ(e.kind(), ErrorKind::Usage);
  EXPECT_EQ(std::string(e.what()), "scale must be positive, got -1.0");
}

TEST(NameTable, ParsesPrintsAndListsFromOneTable) {
  EXPECT_EQ(colour_names().parse("green"), Colour::Green);
  EXPECT_EQ(colour_names().name(Colour::Red), "red");
  EXPECT_EQ(colour_names().choices(), "red or green");
  const Error e = test::error_from([] { colour_names().parse("blue"); });
  EXPECT_EQ(e.kind(), ErrorKind::Usage);
  EXPECT_EQ(std::string(e.what()), "unknown colour 'blue': expected red or green");
  EXPECT_EQ(or_list({"a", "b", "c"}), "a, b or c");
}

}  // namespace
}  // namespace diastereo::io
