#pragma once
// The LibTorch network runners behind one interface, loaded on first use (docs/architecture.md
// §5, "LibTorch on demand"). The runners (DISK + LightGlue, MonSter) live in the shared library
// libdiastereo_torch.so, the only part of the project that links LibTorch; every other library
// and executable reaches them through torch_runners(), which dlopens it the first time a network
// is asked for. A tool that never runs a network never maps LibTorch (~0.6 s and ~130 MB at start
// on this project's reference machine), and a build without LibTorch still builds everything else.
//
// Only LibTorch-free types cross the boundary: the plain buffers and structs of
// match_net/models.hpp and stereo_net/model.hpp. Errors cross as net::NetError.

#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "diastereo/match_net/models.hpp"
#include "diastereo/stereo_net/model.hpp"

namespace diastereo::net {

// A loaded stereo network (stereo_net::StereoModel behind a virtual interface).
class StereoRunner {
 public:
  virtual ~StereoRunner() = default;
  virtual stereo_net::StereoResult run(const stereo_net::PlanarImage& left,
                                       const stereo_net::PlanarImage& right,
                                       const stereo_net::RunOptions& options) const = 0;
  virtual const stereo_net::StereoMetadata& metadata() const = 0;
  virtual std::string device() const = 0;
  virtual stereo_net::Precision precision() const = 0;
  virtual double load_seconds() const = 0;
};

// A loaded keypoint model (match_net::KeypointModel).
class KeypointRunner {
 public:
  virtual ~KeypointRunner() = default;
  virtual match_net::Keypoints run(const match_net::ImageBuffer& image,
                                   std::span<const float> mask) const = 0;
  virtual std::string device() const = 0;
};

// A loaded matcher (match_net::MatcherModel).
class MatcherRunner {
 public:
  virtual ~MatcherRunner() = default;
  virtual match_net::Matches match(const match_net::Keypoints& a, const match_net::Keypoints& b,
                                   float threshold) const = 0;
  virtual std::string device() const = 0;
};

// What libdiastereo_torch.so offers. The constructors' errors are those of the classes they wrap
// (NetError: Input for the model file, Usage for the request, Resource for the device).
class TorchRunners {
 public:
  virtual ~TorchRunners() = default;
  virtual std::unique_ptr<StereoRunner> stereo(const std::string& path,
                                               const stereo_net::ModelRequest& request) const = 0;
  virtual std::unique_ptr<KeypointRunner> keypoints(
      const std::string& path, const std::string& device,
      const match_net::KeypointOptions& options) const = 0;
  virtual std::unique_ptr<MatcherRunner> matcher(
      const std::string& path, const std::string& device,
      const match_net::MatcherOptions& options) const = 0;
  virtual std::string torch_version() const = 0;
};

// The entry point libdiastereo_torch.so exports (extern "C"): the runners when `interface` is
// the interface version it was built with, else null. The version changes with any change to
// the classes above, so a library of another build is refused, not called wrongly.
inline constexpr int kRunnersInterface = 1;
inline constexpr const char* kRunnersEntry = "diastereo_torch_runners";
inline constexpr const char* kRunnersLibrary = "libdiastereo_torch.so";

// Whether this build made the runners (DIASTEREO_WITH_TORCH): when false, torch_runners()
// always throws, without looking for the library.
bool torch_runners_built();

// The runners, loaded on the first call (thread-safe; the library stays loaded). Where from, in
// order: the file named by DIASTEREO_TORCH_RUNNERS; <executable's folder>/../lib/diastereo/
// (the build tree's bin/ and an install's bin/ alike); the build tree's lib/diastereo/ (for test
// executables outside bin/). Throws NetError: Usage when the build has no LibTorch, Resource
// when the library is missing or cannot be loaded (a LibTorch library absent, another build's
// copy), naming the files tried and the loader's message.
const TorchRunners& torch_runners();

// Whether torch_runners() has loaded the library in this process (for tests and diagnostics;
// it loads nothing).
bool torch_runners_loaded();

// The folders torch_runners() looks in, in order (DIASTEREO_TORCH_RUNNERS aside).
std::vector<std::filesystem::path> torch_runner_search_path();

}  // namespace diastereo::net
