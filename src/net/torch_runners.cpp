// libdiastereo_torch.so's entry point: the runner classes behind the interface the rest of the
// project loads on demand (include/diastereo/net/runners.hpp). Each adapter owns the real model
// object and forwards to it; nothing else happens here.
#include <torch/version.h>

#include "diastereo/match_net/models.hpp"
#include "diastereo/net/runners.hpp"
#include "diastereo/stereo_net/model.hpp"

namespace diastereo::net {
namespace {

class Stereo final : public StereoRunner {
 public:
  Stereo(const std::string& path, const stereo_net::ModelRequest& request)
      : model_(path, request) {}
  stereo_net::StereoResult run(const stereo_net::PlanarImage& left,
                               const stereo_net::PlanarImage& right,
                               const stereo_net::RunOptions& options) const override {
    return model_.run(left, right, options);
  }
  const stereo_net::StereoMetadata& metadata() const override { return model_.metadata(); }
  std::string device() const override { return model_.device(); }
  stereo_net::Precision precision() const override { return model_.precision(); }
  double load_seconds() const override { return model_.load_seconds(); }

 private:
  stereo_net::StereoModel model_;
};

class Keypoints final : public KeypointRunner {
 public:
  Keypoints(const std::string& path, const std::string& device,
            const match_net::KeypointOptions& options)
      : model_(path, device, options) {}
  match_net::Keypoints run(const match_net::ImageBuffer& image,
                           std::span<const float> mask) const override {
    return model_.run(image, mask);
  }
  std::string device() const override { return model_.device(); }

 private:
  match_net::KeypointModel model_;
};

class Matcher final : public MatcherRunner {
 public:
  Matcher(const std::string& path, const std::string& device,
          const match_net::MatcherOptions& options)
      : model_(path, device, options) {}
  match_net::Matches match(const match_net::Keypoints& a, const match_net::Keypoints& b,
                           float threshold) const override {
    return model_.match(a, b, threshold);
  }
  std::string device() const override { return model_.device(); }

 private:
  match_net::MatcherModel model_;
};

class Runners final : public TorchRunners {
 public:
  std::unique_ptr<StereoRunner> stereo(const std::string& path,
                                       const stereo_net::ModelRequest& request) const override {
    return std::make_unique<Stereo>(path, request);
  }
  std::unique_ptr<KeypointRunner> keypoints(
      const std::string& path, const std::string& device,
      const match_net::KeypointOptions& options) const override {
    return std::make_unique<Keypoints>(path, device, options);
  }
  std::unique_ptr<MatcherRunner> matcher(const std::string& path, const std::string& device,
                                         const match_net::MatcherOptions& options) const override {
    return std::make_unique<Matcher>(path, device, options);
  }
  std::string torch_version() const override { return TORCH_VERSION; }
};

}  // namespace
}  // namespace diastereo::net

extern "C" __attribute__((visibility("default"))) const diastereo::net::TorchRunners*
diastereo_torch_runners(int interface) {
  static const diastereo::net::Runners runners;
  return interface == diastereo::net::kRunnersInterface ? &runners : nullptr;
}
