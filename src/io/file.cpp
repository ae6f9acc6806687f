#include "diastereo/io/file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "diastereo/core/error.hpp"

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
