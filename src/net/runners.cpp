// Finding and loading libdiastereo_torch.so on first use (include/diastereo/net/runners.hpp,
// docs/architecture.md §5, "LibTorch on demand"). No LibTorch header here: this file is part of
// every executable.
#include "diastereo/net/runners.hpp"

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <string>
#include <system_error>
#include <vector>

#include "diastereo/net/error.hpp"

namespace diastereo::net {
namespace {

namespace fs = std::filesystem;

using Entry = const TorchRunners* (*)(int);

fs::path executable_folder() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::path() : self.parent_path();
}

std::vector<fs::path> candidate_files() {
  std::vector<fs::path> files;
  if (const char* given = std::getenv("DIASTEREO_TORCH_RUNNERS"); given && *given) {
    files.emplace_back(given);
    return files;  // named by the user: nothing else is tried behind their back
  }
  for (const fs::path& folder : torch_runner_search_path())
    files.push_back(folder / kRunnersLibrary);
  return files;
}

struct Loaded {
  const TorchRunners* runners = nullptr;
  std::string error;  // why there are none
};

const TorchRunners* open_runners(const fs::path& file, std::string& why) {
  // RTLD_LOCAL: LibTorch's symbols stay out of the process's global scope (they would otherwise
  // be free to interpose on other libraries').
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* message = dlerror();
    why = message ? message : "dlopen failed";
    return nullptr;
  }
  const auto entry = reinterpret_cast<Entry>(dlsym(handle, kRunnersEntry));
  if (!entry) {
    why = file.string() + " has no " + kRunnersEntry + " (not a diastereo runner library)";
    return nullptr;
  }
  const TorchRunners* runners = entry(kRunnersInterface);
  if (!runners)
    why = file.string() + " is from another diastereo build (runner interface version " +
          "differs from " + std::to_string(kRunnersInterface) + ")";
  // Never dlclose: the runners' objects and LibTorch's threads live until the process ends.
  return runners;
}

Loaded load() {
  Loaded loaded;
  std::string tried;
  for (const fs::path& file : candidate_files()) {
    tried += (tried.empty() ? "" : ", ") + file.string();
    std::error_code error;
    if (!fs::exists(file, error)) continue;
    std::string why;
    if ((loaded.runners = open_runners(file, why))) return loaded;
    loaded.error = "cannot load the LibTorch runners " + file.string() + ": " + why;
    return loaded;
  }
  loaded.error = std::string("the LibTorch runners (") + kRunnersLibrary +
                 ") are not installed beside this executable: looked for " + tried +
                 "; set DIASTEREO_TORCH_RUNNERS to the file";
  return loaded;
}

std::atomic<bool> g_loaded{false};

}  // namespace

bool torch_runners_built() {
#if defined(DIASTEREO_WITH_TORCH)
  return true;
#else
  return false;
#endif
}

std::vector<fs::path> torch_runner_search_path() {
  std::vector<fs::path> folders;
  if (const fs::path bin = executable_folder(); !bin.empty())
    folders.push_back((bin / ".." / "lib" / "diastereo").lexically_normal());
#if defined(DIASTEREO_TORCH_RUNNERS_BUILD_DIR)
  const fs::path build_tree(DIASTEREO_TORCH_RUNNERS_BUILD_DIR);
  if (folders.empty() || folders.front() != build_tree) folders.push_back(build_tree);
#endif
  return folders;
}

const TorchRunners& torch_runners() {
  if (!torch_runners_built())
    throw_net_error(NetErrorKind::Usage,
                    "this build has no LibTorch, so it cannot run a network: rebuild with "
                    "LibTorch (DIASTEREO_WITH_TORCH=ON; scripts/setup.sh installs libtorch-dev)");
  static const Loaded loaded = [] {
    Loaded l = load();
    g_loaded = l.runners != nullptr;
    return l;
  }();
  if (!loaded.runners) throw_net_error(NetErrorKind::Resource, loaded.error);
  return *loaded.runners;
}

bool torch_runners_loaded() {
  return g_loaded;
}

}  // namespace diastereo::net
