#include "diastereo/cli/tool.hpp"

#include <cpl_conv.h>
#include <gdal.h>
#include <proj.h>

#include <iomanip>
#include <iostream>
#include <new>
#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/gdal.hpp"

#ifndef DIASTEREO_GIT_SHA
#define DIASTEREO_GIT_SHA "unknown"
#endif
#ifndef DIASTEREO_TORCH_VERSION
#define DIASTEREO_TORCH_VERSION "none"
#endif

namespace diastereo::cli {
namespace {

constexpr const char* kVersion = "0.1.0";

std::string join_command_line(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    if (i) line += ' ';
    const std::string arg = argv[i];
    const bool plain =
        !arg.empty() && arg.find_first_of(" \t\"'\\$`*?;&|<>()") == std::string::npos;
    if (plain) {
      line += arg;
    } else {
      line += '\'';
      for (char c : arg) line += (c == '\'') ? std::string("'\\''") : std::string(1, c);
      line += '\'';
    }
  }
  return line;
}

// GDAL prints its own warnings to stderr by default; route them through our format and drop
// debug chatter so a tool's stderr stays one `error:` line on failure.
void quiet_gdal_handler(CPLErr level, CPLErrorNum, const char* message) {
  if (level == CE_Warning) std::cerr << "warning: " << message << '\n';
}

void configure_libraries(int threads) {
  io::ensure_gdal_registered();
  CPLSetErrorHandler(quiet_gdal_handler);
  set_openmp_threads(threads);
  if (threads > 0) {
    cv::setNumThreads(threads);
    CPLSetConfigOption("GDAL_NUM_THREADS", std::to_string(threads).c_str());
  }
}

}  // namespace

std::string disparity_summary(const nlohmann::json& doc, const std::string& detail) {
  std::ostringstream out;
  out << "disparity " << doc["size"][0] << "x" << doc["size"][1] << detail << ": " << std::fixed
      << std::setprecision(1) << 100.0 * doc["valid_fraction"].get<double>() << "% valid, "
      << std::setprecision(2) << doc["timings_s"]["total"].get<double>() << " s";
  return out.str();
}

std::string tool_version() {
  return kVersion;
}

std::string version_text(const std::string& tool_name) {
  std::ostringstream out;
  out << tool_name << " (diastereo) " << kVersion << " (git " << DIASTEREO_GIT_SHA << ")\n"
      << "GDAL " << GDALVersionInfo("RELEASE_NAME") << ", PROJ " << proj_info().version
      << ", OpenCV " << CV_VERSION << ", LibTorch " << DIASTEREO_TORCH_VERSION;
  return out.str();
}

Context::Context(std::string tool_name, bool quiet, int threads, std::string command_line)
    : tool_name_(std::move(tool_name)),
      quiet_(quiet),
      threads_(threads),
      command_line_(std::move(command_line)) {}

io::Provenance Context::provenance() const {
  return {tool_name_, tool_version(), command_line_, ""};
}

std::unique_ptr<Progress> Context::progress(const std::string& label) const {
  return make_progress(quiet_ ? ProgressStyle::None : ProgressStyle::Auto, std::cerr,
                       label.empty() ? tool_name_ : label);
}

Tool::Tool(ToolInfo info) : info_(std::move(info)), app_(info_.description, info_.name) {
  app_.footer("Example:\n  " + info_.example);
  app_.set_version_flag("--version", [name = info_.name] { return version_text(name); });
  app_.add_flag("-q,--quiet", quiet_, "Print no progress (errors are still printed)");
  app_.add_option("--threads", threads_, "Worker threads (0: all cores)")
      ->check(CLI::NonNegativeNumber);
  app_.get_formatter()->column_width(34);
}

void Tool::add_dem(io::DemSource& dem, const std::string& use) {
  app_.add_option("--dem", dem.file,
                  "Reference DEM (any raster GDAL reads, in any CRS PROJ knows): " + use)
      ->check(CLI::ExistingFile);
  app_.add_option("--dem-vertical", dem.vertical,
                  std::string("The DEM's vertical datum when its CRS has none: ") +
                      io::kDemVerticalNames + " (default: ellipsoidal, with a warning)")
      ->check([](const std::string& value) {
        try {
          io::check_dem_vertical(value, "--dem-vertical");
        } catch (const Error& e) {
          return std::string(e.what());
        }
        return std::string();
      });
}

void Tool::add_output_format(io::OutputFormat& output) {
  app_.add_option("--of", output.format, "Output raster format: GTiff or COG (GDAL's driver names)")
      ->check(CLI::IsMember(io::output_formats()))
      ->capture_default_str();
  app_.add_option("--co", output.creation_options,
                  "GDAL creation option of the output rasters, KEY=VALUE (repeatable)")
      ->check([](const std::string& value) {
        return io::is_creation_option(value) ? std::string()
                                             : "expected KEY=VALUE, got '" + value + "'";
      })
      ->take_all();
}

int Tool::run(int argc, char** argv, const std::function<int(const Context&)>& body) {
  try {
    app_.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive as "successful" parse errors and print to stdout.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app_.exit(e);
    std::cerr << "error: " << e.what() << " (see " << info_.name << " --help)\n";
    return kExitUsage;
  }
  try {
    configure_libraries(threads_);
    const Context context(info_.name, quiet_, threads_, join_command_line(argc, argv));
    return body(context);
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return exit_code(e.kind());
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory (try a smaller tile, a narrower range or "
                 "--memory-limit-mb)\n";
    return kExitResource;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitOther;
  }
}

}  // namespace diastereo::cli
