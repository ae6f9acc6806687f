// Loading and calling the stereo network; precision through autocast.
#include "network.hpp"

#include <ATen/autocast_mode.h>
#include <torch/version.h>

#include <filesystem>

#if defined(DIASTEREO_WITH_AOTI)
#include <torch/csrc/inductor/aoti_package/model_package_loader.h>
#endif

#include "diastereo/net/error.hpp"
#include "diastereo/net/torch_support.hpp"

namespace diastereo::stereo_net {
namespace {

using diastereo::net::message_of;
using diastereo::net::NetErrorKind;
using diastereo::net::throw_net_error;

bool is_package(const std::string& path) {
  return std::filesystem::path(path).extension() == ".pt2";
}

// Autocast for one call, restored afterwards (the switches are thread-local).
class AutocastScope {
 public:
  AutocastScope(Precision precision, const torch::Device& device) {
    if (precision == Precision::Fp32) return;
    const auto dtype = precision == Precision::Fp16 ? at::kHalf : at::kBFloat16;
    cuda_ = device.is_cuda();
    if (cuda_) {
      saved_dtype_ = at::autocast::get_autocast_gpu_dtype();
      saved_enabled_ = at::autocast::is_enabled();
      at::autocast::set_autocast_gpu_dtype(dtype);
      at::autocast::set_enabled(true);
    } else {
      saved_dtype_ = at::autocast::get_autocast_cpu_dtype();
      saved_enabled_ = at::autocast::is_cpu_enabled();
      at::autocast::set_autocast_cpu_dtype(dtype);
      at::autocast::set_cpu_enabled(true);
    }
    active_ = true;
  }
  ~AutocastScope() {
    if (!active_) return;
    if (cuda_) {
      at::autocast::set_enabled(saved_enabled_);
      at::autocast::set_autocast_gpu_dtype(saved_dtype_);
    } else {
      at::autocast::set_cpu_enabled(saved_enabled_);
      at::autocast::set_autocast_cpu_dtype(saved_dtype_);
    }
    at::autocast::clear_cache();
  }
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool active_ = false, cuda_ = false, saved_enabled_ = false;
  at::ScalarType saved_dtype_ = at::kFloat;
};

std::vector<std::string> methods_of(const StereoMetadata& metadata) {
  std::vector<std::string> methods;
  for (const InputShape& s : metadata.shapes) methods.push_back(s.method);
  if (methods.empty()) methods.push_back("forward");
  return methods;
}

}  // namespace

#if defined(DIASTEREO_WITH_AOTI)
// One package per file; several shapes are several models inside it, named by the methods.
struct Network::Packages {
  std::map<std::string, std::unique_ptr<torch::inductor::AOTIModelPackageLoader>> by_method;
};
#else
struct Network::Packages {};
#endif

Network::Network(const std::string& path, const StereoMetadata& metadata, torch::Device device)
    : path_(path), device_(device) {
  if (is_package(path)) {
#if defined(DIASTEREO_WITH_AOTI)
    packages_ = std::make_unique<Packages>();
    for (const std::string& method : methods_of(metadata)) {
      try {
        // A single-shape package keeps AOTInductor's default model name.
        const std::string name = metadata.shapes.size() <= 1 ? "model" : method;
        packages_->by_method[method] =
            std::make_unique<torch::inductor::AOTIModelPackageLoader>(path, name);
      } catch (const std::exception& error) {
        throw_net_error(NetErrorKind::Input, path, " cannot be loaded as an AOTInductor package (",
                        message_of(error), ")");
      }
    }
    return;
#else
    throw_net_error(NetErrorKind::Input, path,
                    ": AOTInductor packages (.pt2) need LibTorch >= 2.6, and this build uses "
                    "LibTorch ",
                    TORCH_VERSION,
                    "; export TorchScript (.pt) instead (scripts/export_monster.py)");
#endif
  }
  try {
    module_ = torch::jit::load(path, device);
  } catch (const std::exception& error) {
    throw_net_error(NetErrorKind::Input, path, " cannot be loaded as TorchScript (",
                    message_of(error), ")");
  }
  module_->eval();
  for (const std::string& method : methods_of(metadata)) {
    if (!module_->find_method(method))
      throw_net_error(NetErrorKind::Input, path, " has no method '", method,
                      "', which its diastereo.json \"input_shapes\" names");
  }
}

Network::~Network() = default;

torch::Tensor Network::call(const std::string& method, const torch::Tensor& left,
                            const torch::Tensor& right) const {
#if defined(DIASTEREO_WITH_AOTI)
  if (packages_) {
    const std::vector<torch::Tensor> out = packages_->by_method.at(method)->run({left, right});
    if (out.size() != 1)
      throw_net_error(NetErrorKind::Input, path_, " returned ", out.size(),
                      " tensors; a stereo network returns one disparity");
    return out[0];
  }
#endif
  // The optimising executor fuses kernels after a few runs, which can change the last bits of a
  // result between calls; the same input must give the same disparity every time.
  torch::jit::GraphOptimizerEnabledGuard no_fusion(false);
  const c10::IValue out = module_->get_method(method)({left, right});
  if (!out.isTensor())
    throw_net_error(NetErrorKind::Input, path_, " returned a ", out.tagKind(),
                    "; a stereo network returns one disparity tensor (test_mode=True)");
  return out.toTensor();
}

torch::Tensor Network::forward(const std::string& method, const torch::Tensor& left,
                               const torch::Tensor& right, Precision precision) const {
  torch::Tensor out;
  {
    c10::InferenceMode inference;
    AutocastScope autocast(precision, device_);
    out = call(method, left, right);
  }
  const int64_t b = left.size(0), h = left.size(2), w = left.size(3);
  const bool shaped = (out.dim() == 4 && out.size(1) == 1) || out.dim() == 3;
  if (!shaped || out.size(0) != b || out.size(-2) != h || out.size(-1) != w)
    throw_net_error(NetErrorKind::Input, path_, " returned a disparity of shape ", out.sizes(),
                    " for inputs of shape ", left.sizes(), "; expected ", b, "x1x", h, "x", w);
  return out.reshape({b, h, w}).to(torch::kCPU, torch::kFloat32).contiguous();
}

}  // namespace diastereo::stereo_net
