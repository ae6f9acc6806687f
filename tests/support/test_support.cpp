#include "support/test_support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace diastereo::test {
namespace fs = std::filesystem;

fs::path data_dir() {
  if (const char* env = std::getenv("DIASTEREO_TEST_DATA"); env && *env) return env;
  return DIASTEREO_DEFAULT_TEST_DATA;
}

fs::path data_file(const std::string& relative) {
  fs::path p = data_dir() / relative;
  return fs::exists(p) ? p : fs::path();
}

std::string missing_data_message(const std::string& relative) {
  return "test data not found: " + (data_dir() / relative).string() +
         " (set DIASTEREO_TEST_DATA to the shared data folder)";
}

ScratchDir::ScratchDir() {
  static std::atomic<int> counter{0};
  std::random_device rd;
  path_ = fs::temp_directory_path() / ("diastereo-test-" + std::to_string(getpid()) + "-" +
                                       std::to_string(counter++) + "-" + std::to_string(rd()));
  fs::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

CommandResult run_tool(const std::string& tool, const std::string& args) {
  return run_command(std::string(DIASTEREO_BIN_DIR) + "/" + tool + " " + args);
}

CommandResult run_command(const std::string& command_line) {
  ScratchDir capture;
  const fs::path out = capture / "stdout", err = capture / "stderr";
  const std::string command = command_line + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = read_text(out);
  result.err = read_text(err);
  return result;
}

}  // namespace diastereo::test
