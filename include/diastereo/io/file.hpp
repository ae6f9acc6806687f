#pragma once
// Reading whole files, and their digests (writing them is atomic_file.hpp's).

#include <filesystem>
#include <string>

namespace diastereo::io {

// The whole file as bytes; Error(Input) naming the file when it cannot be read.
std::string read_file(const std::filesystem::path& path);

// SHA-256 (FIPS 180-4) of a file as lower-case hex, read in blocks (a model file is gigabytes),
// to record which input produced an output; Error(Input) when the file cannot be read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace diastereo::io
