#pragma once
// What every fuzz target shares: the input as a file (most readers take paths, as users give
// them), and the rule that a reader may refuse an input only with a diastereo::Error. Anything
// else (another exception, a crash, a sanitizer report, a leak, a hang) is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "diastereo/core/error.hpp"

namespace diastereo::fuzz {

// A folder of this process (on tmpfs when there is one: a file per input must be cheap).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path base =
        std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    std::filesystem::path d = base / ("diastereo_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size,
                                         const std::string& name) {
  const std::filesystem::path path = scratch() / name;
  if (!path.parent_path().empty()) std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Runs `read`; a diastereo::Error is the expected refusal of a bad input.
template <class F>
void expect_clean_refusal(F&& read) {
  try {
    read();
  } catch (const Error&) {
  }
}

}  // namespace diastereo::fuzz
