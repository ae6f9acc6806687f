#pragma once
// Outputs are written under a temporary name (`X.tmp-<pid>`) and renamed when complete
// (docs/architecture.md §7), so a killed run never leaves a file that looks finished. Write to
// temp_path(), then commit(); an AtomicFile destroyed without commit removes its temporary.

#include <filesystem>
#include <string>

namespace diastereo::io {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& final_path() const { return final_; }
  // Renames the temporary onto the final name (replacing an older file). Throws Error on failure.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Writes `contents` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace diastereo::io
