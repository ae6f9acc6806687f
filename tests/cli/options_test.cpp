// A table's rows as a tool's flags (cli/options.hpp): spelled from the key, with --no-KEY for a
// Bool and the former spellings, checked as the config's reader checks, refused as usage errors.

#include "diastereo/cli/options.hpp"

#include <gtest/gtest.h>

namespace diastereo::cli {
namespace {

struct Settings {
  int left_right_tau = 2;
  bool median = true;
  std::optional<bool> fix;
  std::vector<std::string> notes;
  double band = 10;
  std::optional<double> limit = 4;
};

const io::OptionTable<Settings>& table() {
  static const io::OptionTable<Settings> t = [] {
    io::OptionTable<Settings> t;
    t.field(
        {.key = "left_right_tau",
         .help = "Tolerance",
         .unit = "px",
         .expected = ">= 0",
         .former_flags = {"--lr-tau"}},
        [](auto& s) -> auto& { return s.left_right_tau; }, [](int v) { return v >= 0; });
    t.field(
        {.key = "median", .help = "Median", .former_flags = {"!--no-filter"}},
        [](auto& s) -> auto& { return s.median; });
    t.field(
        {.key = "fix", .help = "Fix"}, [](auto& s) -> auto& { return s.fix; });
    t.field(
        {.key = "notes", .help = "Notes"}, [](auto& s) -> auto& { return s.notes; });
    t.field(
        {.key = "band", .help = "Band", .on_command_line = false},
        [](auto& s) -> auto& { return s.band; });
    t.custom(
        {.key = "limit", .type = io::OptionType::Number, .help = "Limit", .nullable = true},
        [](const Settings& s) { return s.limit ? nlohmann::json(*s.limit) : nlohmann::json(); },
        [](Settings& s, const nlohmann::json& v) {
          s.limit = v.is_null() ? std::nullopt : std::optional(v.get<double>());
        });
    return t;
  }();
  return t;
}

Settings parse(std::vector<std::string> args) {
  Settings s;
  CLI::App app("test");
  add_options(app, table(), s);
  args.insert(args.begin(), "test");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  app.parse(static_cast<int>(argv.size()), argv.data());
  return s;
}

TEST(OptionFlags, AreSpelledFromTheKeyAndKeepTheirFormerNames) {
  EXPECT_EQ(parse({}).left_right_tau, 2);
  EXPECT_EQ(parse({"--left-right-tau", "5"}).left_right_tau, 5);
  EXPECT_EQ(parse({"--lr-tau", "4"}).left_right_tau, 4);
  EXPECT_FALSE(parse({"--no-median"}).median);
  EXPECT_FALSE(parse({"--no-filter"}).median);
  EXPECT_TRUE(parse({"--median"}).median);
  EXPECT_EQ(parse({"--fix", "on"}).fix, std::optional<bool>(true));
  EXPECT_EQ(parse({"--fix", "off"}).fix, std::optional<bool>(false));
  EXPECT_FALSE(parse({"--fix", "auto"}).fix.has_value());
  // A number that may be absent takes null, none or inf for "none".
  EXPECT_EQ(parse({"--limit", "2.5"}).limit, std::optional<double>(2.5));
  for (const char* none : {"inf", "none", "null"}) EXPECT_FALSE(parse({"--limit", none}).limit);
  EXPECT_EQ(parse({"--notes", "a=1", "--notes", "b=2"}).notes,
            (std::vector<std::string>{"a=1", "b=2"}));
}

TEST(OptionFlags, RefuseWhatTheTableRefusesAsUsageErrors) {
  EXPECT_THROW(parse({"--left-right-tau", "-1"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--left-right-tau", "1.5"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--left-right-tau", "x"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--fix", "maybe"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--band", "3"}), CLI::ParseError);  // not on the command line
  try {
    parse({"--left-right-tau", "-1"});
  } catch (const CLI::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("must be >= 0"), std::string::npos) << e.what();
  }
}

TEST(OptionFlags, HelpShowsTheUnitAndTheStagesDefault) {
  Settings s;
  CLI::App app("test");
  add_options(app, table(), s);
  const std::string help = app.help();
  EXPECT_NE(help.find("--left-right-tau"), std::string::npos);
  EXPECT_NE(help.find("(px)"), std::string::npos);
  EXPECT_NE(help.find("=2"), std::string::npos) << help;
}

}  // namespace
}  // namespace diastereo::cli
