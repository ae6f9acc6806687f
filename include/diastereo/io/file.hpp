#pragma once
// Reading whole files, and their digests (writing them is atomic_file.hpp's).

#include <filesystem>
#include <string>
#include <vector>

namespace diastereo::io {

// The whole file as bytes; Error(Input) naming the file when it cannot be read.
std::string read_file(const std::filesystem::path& path);

// SHA-256 (FIPS 180-4) of a file as lower-case hex, read in blocks (a model file is gigabytes),
// to record which input produced an output; Error(Input) when the file cannot be read.
std::string sha256_file(const std::filesystem::path& path);

// Error(Usage) when an output (or its sidecar X.json) is one of the inputs, by any path that
// leads to the same file: the run would overwrite what it reads. Empty paths are ignored.
void refuse_output_over_inputs(const std::vector<std::filesystem::path>& outputs,
                               const std::vector<std::filesystem::path>& inputs);

}  // namespace diastereo::io
