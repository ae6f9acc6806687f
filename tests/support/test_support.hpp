#pragma once
// Helpers every test executable shares: where the real data lives, scratch folders, running
// an executable and capturing what it says.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "diastereo/core/error.hpp"

namespace diastereo::test {

// DIASTEREO_TEST_DATA from the environment, else the configured default (../shared/data).
std::filesystem::path data_dir();
// data_dir()/relative if it exists, else an empty path (the caller skips with a message).
std::filesystem::path data_file(const std::string& relative);
std::string missing_data_message(const std::string& relative);

// A fresh, empty folder for one test, removed when the object goes away.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

void write_text(const std::filesystem::path& path, const std::string& text);
inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
std::string read_text(const std::filesystem::path& path);

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// The diastereo::Error that `call` throws; a test failure (and a Runtime error) if none.
template <class F>
Error error_from(F&& call) {
  try {
    call();
  } catch (const Error& error) {
    return error;
  }
  ADD_FAILURE() << "expected a diastereo::Error";
  return Error(ErrorKind::Runtime, "");
}

// A path in single quotes, for the command lines of run_tool.
inline std::string shell_quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

// Runs build/bin/<tool> with `args` (already shell-quoted by the caller where needed).
CommandResult run_tool(const std::string& tool, const std::string& args);
// Any shell command line (already quoted), its output captured the same way.
CommandResult run_command(const std::string& command_line);

}  // namespace diastereo::test

// Skips the current test, saying which file of the shared data is missing.
#define DIASTEREO_REQUIRE_DATA(var, relative)                               \
  const std::filesystem::path var = ::diastereo::test::data_file(relative); \
  if (var.empty()) GTEST_SKIP() << ::diastereo::test::missing_data_message(relative)
