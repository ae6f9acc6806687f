#include "diastereo/io/file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/sidecar.hpp"

namespace diastereo::io {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw_input_error(path.string(), ": file not found");
  if (fs::is_directory(path, ec))
    throw_input_error(path.string(), ": is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path.string(), ": cannot open for reading: ", std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace diastereo::io

namespace diastereo::io {

namespace {

// The same file by any path: equivalent() when both exist, else the normalised absolute paths.
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ec;
  if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec))
    return std::filesystem::equivalent(a, b, ec);
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

}  // namespace

void refuse_output_over_inputs(const std::vector<std::filesystem::path>& outputs,
                               const std::vector<std::filesystem::path>& inputs) {
  for (const std::filesystem::path& out : outputs) {
    if (out.empty()) continue;
    const std::filesystem::path sidecar = sidecar_path_for(out);
    for (const std::filesystem::path& in : inputs)
      if (!in.empty() && (same_file(out, in) || same_file(sidecar, in)))
        throw_usage_error(out.string(), ": the output would overwrite the input ", in.string(),
                          " (the same file); write it somewhere else");
  }
}

}  // namespace diastereo::io
