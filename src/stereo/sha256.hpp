#pragma once
// SHA-256 of a file (FIPS 180-4), to record which model produced a disparity. Private to the
// stereo module.

#include <filesystem>
#include <string>

namespace diastereo::stereo {

// Lower-case hex digest; Error(Input) when the file cannot be read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace diastereo::stereo
