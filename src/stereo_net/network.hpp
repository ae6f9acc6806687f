#pragma once
// The loaded stereo network behind one interface: a TorchScript module (one method per exported
// shape) or, with LibTorch >= 2.6, AOTInductor packages. Private to the runner library.

#include <torch/script.h>

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "diastereo/stereo_net/metadata.hpp"
#include "diastereo/stereo_net/model.hpp"

namespace diastereo::stereo_net {

class Network {
 public:
  // Loads `path` onto `device` and checks that every method the metadata names exists.
  Network(const std::string& path, const StereoMetadata& metadata, torch::Device device);
  ~Network();

  // The model's disparity for a batch: inputs B×C×H×W, output B×H×W float32 on the host.
  // Throws NetError(Input) when the output is not B×1×H×W or B×H×W.
  torch::Tensor forward(const std::string& method, const torch::Tensor& left,
                        const torch::Tensor& right, Precision precision) const;

 private:
  torch::Tensor call(const std::string& method, const torch::Tensor& left,
                     const torch::Tensor& right) const;

  std::string path_;
  torch::Device device_;
  std::optional<torch::jit::Module> module_;
  struct Packages;
  std::unique_ptr<Packages> packages_;
};

}  // namespace diastereo::stereo_net
