// The exit codes of docs/architecture.md §7 come from one place: what each kind of failure of
// a tool's body, and a wrong command line, make cli::Tool::run return.

#include <gtest/gtest.h>

#include <new>
#include <stdexcept>

#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"

namespace diastereo::cli {
namespace {

int run_tool(const std::function<int(const Context&)>& body, std::vector<std::string> args = {}) {
  Tool tool({"exit-code-test", "A tool of the test.", "exit-code-test"});
  int value = 0;
  tool.app().add_option("--value", value, "A number")->check(CLI::NonNegativeNumber);
  std::vector<std::string> storage{"exit-code-test", "--quiet"};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : storage) argv.push_back(a.data());
  return tool.run(static_cast<int>(argv.size()), argv.data(), body);
}

TEST(ExitCodes, EachErrorKindHasItsDocumentedStatus) {
  EXPECT_EQ(exit_code(ErrorKind::Usage), 2);
  EXPECT_EQ(exit_code(ErrorKind::Input), 3);
  EXPECT_EQ(exit_code(ErrorKind::Resource), 4);
  EXPECT_EQ(exit_code(ErrorKind::Runtime), 1);
  EXPECT_EQ(kExitPartial, 5);
}

TEST(ExitCodes, ToolRunTurnsEachFailureIntoItsStatus) {
  EXPECT_EQ(run_tool([](const Context&) { return 0; }), 0);
  EXPECT_EQ(run_tool([](const Context&) -> int { throw_usage_error("bad flags"); }), kExitUsage);
  EXPECT_EQ(run_tool([](const Context&) -> int { throw_input_error("bad file"); }), kExitInput);
  EXPECT_EQ(run_tool([](const Context&) -> int { throw_resource_error("no room"); }),
            kExitResource);
  EXPECT_EQ(run_tool([](const Context&) -> int { throw std::bad_alloc(); }), kExitResource);
  EXPECT_EQ(run_tool([](const Context&) -> int { throw std::logic_error("bug"); }), kExitOther);
  EXPECT_EQ(run_tool([](const Context&) { return kExitPartial; }), kExitPartial);
}

TEST(ExitCodes, AWrongCommandLineIsAUsageError) {
  const auto body = [](const Context&) { return 0; };
  EXPECT_EQ(run_tool(body, {"--no-such-flag"}), kExitUsage);
  EXPECT_EQ(run_tool(body, {"--value", "-3"}), kExitUsage);
  EXPECT_EQ(run_tool(body, {"--value", "7"}), 0);
}

}  // namespace
}  // namespace diastereo::cli
