#pragma once
// The command-line layer every executable shares (GDAL's *_bin.cpp role): common options,
// --help with a description and an example, --version with dependency versions, progress on
// stderr, and the single catch that turns errors into `error: …` and the exit codes of
// docs/architecture.md §7. Executables declare their own options on app() and do their work in
// the body passed to run(); the options live in the executable's main, never in globals.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/progress.hpp"
#include "diastereo/io/dem.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"

namespace diastereo::cli {

struct ToolInfo {
  std::string name;         // e.g. "rpc-info"
  std::string description;  // one paragraph for --help
  std::string example;      // one or more example command lines
};

// What the body of an executable gets: the parsed common options and a progress factory.
class Context {
 public:
  Context(std::string tool_name, bool quiet, int threads, std::string command_line);
  bool quiet() const { return quiet_; }
  int threads() const { return threads_; }
  const std::string& tool_name() const { return tool_name_; }
  const std::string& command_line() const { return command_line_; }
  // A progress sink on stderr labelled `label`: terminal bar, log lines, or nothing (--quiet).
  std::unique_ptr<Progress> progress(const std::string& label = {}) const;
  // Who wrote an output, for its sidecar: this tool, its version and command line.
  io::Provenance provenance() const;
  // Execution settings for library calls, reporting into `progress` (may be null).
  Execution execution(Progress* progress = nullptr) const { return {threads_, progress}; }

 private:
  std::string tool_name_;
  bool quiet_;
  int threads_;
  std::string command_line_;
};

class Tool {
 public:
  explicit Tool(ToolInfo info);
  CLI::App& app() { return app_; }
  // The shared `--of GTiff|COG` and `--co KEY=VALUE` options (GDAL's convention) of the rasters
  // a tool writes; `output`'s format is the default shown in --help.
  void add_output_format(io::OutputFormat& output);
  // The inputs every tool names the same way: a required positional argument that must exist
  // (a file, or with `any_path` a file or a folder), and the required output -o,--out.
  template <class T>
  CLI::Option* add_input(const std::string& name, T& value, const std::string& help,
                         bool any_path = false) {
    return app_.add_option(name, value, help)
        ->required()
        ->check(any_path ? CLI::Validator(CLI::ExistingPath) : CLI::Validator(CLI::ExistingFile));
  }
  template <class T>
  CLI::Option* add_output(T& value, const std::string& help) {
    return app_.add_option("-o,--out", value, help)->required();
  }
  // --dem FILE (its use said by `use`) and --dem-vertical DATUM (checked), bound to `dem`.
  void add_dem(io::DemSource& dem, const std::string& use);
  // Parses argv, applies --threads, runs `body` and returns the process exit code.
  int run(int argc, char** argv, const std::function<int(const Context&)>& body);

 private:
  ToolInfo info_;
  CLI::App app_;
  bool quiet_ = false;
  int threads_ = 0;
};

// The status line of a disparity sidecar (sgm-match, monster-infer): "disparity WxH<detail>:
// V% valid, T s".
std::string disparity_summary(const nlohmann::json& sidecar, const std::string& detail);

// Tool version, git sha and the versions of GDAL, PROJ, OpenCV and LibTorch.
std::string version_text(const std::string& tool_name);
std::string tool_version();

}  // namespace diastereo::cli
