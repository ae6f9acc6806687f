#include "diastereo/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "diastereo/core/error.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;

AtomicFile::AtomicFile(fs::path final_path) : final_(std::move(final_path)) {
  if (final_.empty()) throw_usage_error("output path is empty");
  const fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    throw_usage_error(final_.string(), ": output folder ", parent.string(), " does not exist");
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(getpid());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(temp_, final_, ec);
  if (ec)
    throw_runtime_error("cannot rename ", temp_.string(), " to ", final_.string(), ": ",
                        ec.message());
  committed_ = true;
}

void write_file_atomically(const fs::path& path, const std::string& contents) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out)
      throw_runtime_error("cannot create ", file.temp_path().string(), ": ", std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) throw_resource_error("cannot write ", path.string(), " (disk full?)");
  }
  file.commit();
}

}  // namespace diastereo::io
