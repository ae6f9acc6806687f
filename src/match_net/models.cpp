// The LibTorch side of the learned matcher: device choice, loading a TorchScript archive (or an
// AOTInductor package), the preprocessing a keypoint model's metadata prescribes, and checking
// what the networks return against the contract of docs/learned-matching.md.
#include "diastereo/match_net/models.hpp"

#include <torch/cuda.h>
#include <torch/script.h>
#include <torch/version.h>

#if defined(DIASTEREO_WITH_AOTI)
#include <torch/csrc/inductor/aoti_package/model_package_loader.h>
#endif

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "diastereo/net/error.hpp"
#include "diastereo/net/torch_support.hpp"

namespace diastereo::match_net {

using net::guarded;
using net::message_of;
using net::NetError;
using net::NetErrorKind;
using net::resolve_device;
using net::throw_net_error;
namespace {

torch::Device device_for(const std::string& text, const ModelMetadata& metadata,
                         const std::string& path) {
  return resolve_device(text, metadata.device, path);
}

// ---------------------------------------------------------------------------------------------
// Which model a file is, and whether it is the one asked for.

void check_role(const ModelMetadata& metadata, ModelRole wanted, const std::string& path) {
  if (metadata.role == wanted || metadata.role == ModelRole::Both) return;
  const char* needed = wanted == ModelRole::Keypoints ? "keypoint model" : "matcher";
  throw_net_error(NetErrorKind::Input, path, " is a '", metadata.architecture,
                  "' model with output \"", metadata.output, "\" (diastereo.json), not a ", needed);
}

// A combined archive ("disk+lightglue") names its keypoint part first.
std::string architecture_part(const ModelMetadata& metadata, ModelRole wanted) {
  if (metadata.role != ModelRole::Both) return metadata.architecture;
  const auto plus = metadata.architecture.find('+');
  if (plus == std::string::npos) return metadata.architecture;
  return wanted == ModelRole::Keypoints ? metadata.architecture.substr(0, plus)
                                        : metadata.architecture.substr(plus + 1);
}

void check_architecture(const ModelMetadata& metadata, ModelRole wanted,
                        const std::string& expected, const std::string& path) {
  if (expected.empty() || architecture_part(metadata, wanted) == expected) return;
  throw_net_error(NetErrorKind::Input, path, " is a '", metadata.architecture,
                  "' model (diastereo.json \"architecture\"), but '", expected, "' was asked for");
}

std::string method_for(const ModelMetadata& metadata, ModelRole wanted) {
  if (metadata.role != ModelRole::Both) return "forward";
  return wanted == ModelRole::Keypoints ? "extract" : "match";
}

// ---------------------------------------------------------------------------------------------
// A loaded network: a TorchScript module, or an AOTInductor package where LibTorch >= 2.6.

bool is_package(const std::string& path) {
  return std::filesystem::path(path).extension() == ".pt2";
}

class Network {
 public:
  Network(const std::string& path, const ModelMetadata& metadata, torch::Device device,
          std::string method)
      : path_(path), method_(std::move(method)) {
    if (is_package(path)) {
      load_package(metadata);
    } else {
      load_torchscript(device);
    }
  }

  // Calls the model and returns its `names.size()` outputs in the contract's order.
  std::vector<torch::Tensor> call(const std::vector<torch::Tensor>& inputs,
                                  const std::vector<std::string>& names) const {
    c10::InferenceMode inference;
#if defined(DIASTEREO_WITH_AOTI)
    if (package_) return unpack(c10::IValue(package_->run(inputs)), names);
#endif
    // The optimising executor fuses kernels after a few runs, which can change the last bits of
    // a result between the first and the third call; we want the same answer every time. The
    // switch is thread-local, so the guard does not disturb other threads.
    torch::jit::GraphOptimizerEnabledGuard no_fusion(false);
    std::vector<c10::IValue> args(inputs.begin(), inputs.end());
    return unpack(module_->get_method(method_)(std::move(args)), names);
  }

 private:
  void load_torchscript(torch::Device device) {
    try {
      module_ = torch::jit::load(path_, device);
    } catch (const std::exception& error) {
      throw_net_error(NetErrorKind::Input, path_, " cannot be loaded as TorchScript (",
                      message_of(error), ")");
    }
    module_->eval();
    if (!module_->find_method(method_)) {
      throw_net_error(NetErrorKind::Input, path_, " has no method '", method_,
                      "', which its diastereo.json \"output\" requires");
    }
  }

  void load_package([[maybe_unused]] const ModelMetadata& metadata) {
#if defined(DIASTEREO_WITH_AOTI)
    if (metadata.role == ModelRole::Both) {
      throw_net_error(NetErrorKind::Input, path_,
                      ": an AOTInductor package holds one model; export the keypoint model and "
                      "the matcher as two packages");
    }
    try {
      package_ = std::make_shared<torch::inductor::AOTIModelPackageLoader>(path_);
    } catch (const std::exception& error) {
      throw_net_error(NetErrorKind::Input, path_, " cannot be loaded as an AOTInductor package (",
                      message_of(error), ")");
    }
#else
    throw_net_error(NetErrorKind::Input, path_,
                    ": AOTInductor packages (.pt2) need LibTorch >= 2.6, and this build uses "
                    "LibTorch ",
                    TORCH_VERSION, "; use the TorchScript export (.pt) instead");
#endif
  }

  torch::Tensor tensor_of(const c10::IValue& value, const std::string& name) const {
    if (!value.isTensor()) {
      throw_net_error(NetErrorKind::Input, path_, " returned a ", value.tagKind(), " for '", name,
                      "'; the contract wants a tensor");
    }
    return value.toTensor();
  }

  // A tuple or list in the contract's order, or a dict keyed by the contract's names.
  std::vector<torch::Tensor> unpack(const c10::IValue& out,
                                    const std::vector<std::string>& names) const {
    std::vector<c10::IValue> items;
    if (out.isTuple()) {
      const auto& elements = out.toTupleRef().elements();
      items.assign(elements.begin(), elements.end());
    } else if (out.isList()) {
      const auto list = out.toListRef();
      items.assign(list.begin(), list.end());
    } else if (out.isGenericDict()) {
      items = dict_items(out.toGenericDict(), names);
    } else {
      items.push_back(out);
    }
    if (items.size() != names.size()) {
      throw_net_error(NetErrorKind::Input, path_, " returned ", items.size(),
                      " outputs; the contract has ", names.size(), " (docs/learned-matching.md)");
    }
    std::vector<torch::Tensor> tensors;
    for (std::size_t i = 0; i < items.size(); ++i) tensors.push_back(tensor_of(items[i], names[i]));
    return tensors;
  }

  std::vector<c10::IValue> dict_items(const c10::impl::GenericDict& dict,
                                      const std::vector<std::string>& names) const {
    std::vector<c10::IValue> items;
    for (const auto& name : names) {
      if (!dict.contains(name)) {
        throw_net_error(NetErrorKind::Input, path_, " returned a dict without '", name, "'");
      }
      items.push_back(dict.at(name));
    }
    return items;
  }

  std::string path_;
  std::string method_;
  std::optional<torch::jit::Module> module_;
#if defined(DIASTEREO_WITH_AOTI)
  std::shared_ptr<torch::inductor::AOTIModelPackageLoader> package_;
#endif
};

// ---------------------------------------------------------------------------------------------
// Output tensors: shapes checked, a leading batch dimension of 1 accepted, copied to the host.

torch::Tensor unbatched(torch::Tensor t, int64_t dims) {
  if (t.dim() == dims + 1 && t.size(0) == 1) return t.squeeze(0);
  return t;
}

[[noreturn]] void bad_output(const std::string& path, const std::string& name,
                             const torch::Tensor& t, const std::string& wanted) {
  throw_net_error(NetErrorKind::Input, path, " returned '", name, "' of shape ", t.sizes(),
                  "; the contract wants ", wanted, " (docs/learned-matching.md)");
}

std::vector<float> host_floats(const torch::Tensor& t) {
  const torch::Tensor host = t.to(torch::kCPU, torch::kFloat32).contiguous();
  return std::vector<float>(host.data_ptr<float>(), host.data_ptr<float>() + host.numel());
}

std::vector<int64_t> host_indices(const torch::Tensor& t) {
  const torch::Tensor host = t.to(torch::kCPU, torch::kInt64).contiguous();
  return std::vector<int64_t>(host.data_ptr<int64_t>(), host.data_ptr<int64_t>() + host.numel());
}

// What a keypoint model returned, in network-input coordinates.
struct RawKeypoints {
  std::vector<float> xy, scores, descriptors;
  int dim = 0;
};

RawKeypoints keypoint_outputs(const std::vector<torch::Tensor>& out, const ModelMetadata& metadata,
                              const std::string& path) {
  const torch::Tensor xy = unbatched(out[0], 2), scores = unbatched(out[1], 1),
                      desc = unbatched(out[2], 2);
  if (xy.dim() != 2 || xy.size(1) != 2) bad_output(path, "keypoints", xy, "N×2 (x, y)");
  const int64_t n = xy.size(0);
  if (scores.dim() != 1 || scores.size(0) != n) bad_output(path, "scores", scores, "N");
  if (desc.dim() != 2 || desc.size(0) != n) bad_output(path, "descriptors", desc, "N×D");
  if (metadata.descriptor_dim > 0 && desc.size(1) != metadata.descriptor_dim) {
    bad_output(path, "descriptors", desc,
               "D = " + std::to_string(metadata.descriptor_dim) + " (diastereo.json)");
  }
  if (!xy.is_floating_point() || !desc.is_floating_point()) {
    bad_output(path, "keypoints/descriptors", xy, "floating-point values");
  }
  return {host_floats(xy), host_floats(scores), host_floats(desc), static_cast<int>(desc.size(1))};
}

Keypoints gather_keypoints(const RawKeypoints& raw, const std::vector<std::size_t>& kept,
                           const InputPlan& plan) {
  Keypoints result;
  result.dim = raw.dim;
  result.image_size = {plan.width, plan.height};
  for (const std::size_t i : kept) {
    const auto [x, y] = to_full_image(plan, raw.xy[2 * i], raw.xy[2 * i + 1]);
    result.xy.push_back(static_cast<float>(x));
    result.xy.push_back(static_cast<float>(y));
    result.scores.push_back(raw.scores[i]);
    const auto first = raw.descriptors.begin() + static_cast<std::ptrdiff_t>(i * raw.dim);
    result.descriptors.insert(result.descriptors.end(), first, first + raw.dim);
  }
  return result;
}

// ---------------------------------------------------------------------------------------------
// Preprocessing, in LightGlue's order: value scaling, resize, channel stacking, padding.

void check_image(const ImageBuffer& image, const ModelMetadata& metadata, const std::string& path) {
  const auto expected = static_cast<std::size_t>(std::max(image.width, 0)) *
                        std::max(image.height, 0) * std::max(image.channels, 0);
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.data.size() != expected) {
    throw_net_error(NetErrorKind::Usage, "image buffer of ", image.width, "x", image.height, "x",
                    image.channels, " holds ", image.data.size(), " values");
  }
  if (image.range[0] == image.range[1]) {
    throw_net_error(NetErrorKind::Usage, "image value range must not be empty");
  }
  const bool stackable = image.channels == 1 && metadata.channels == 3;
  if (image.channels != metadata.channels && !stackable) {
    throw_net_error(NetErrorKind::Input, path, " takes ", metadata.channels,
                    "-channel images (diastereo.json \"channels\"), not ", image.channels,
                    "-channel ones");
  }
}

torch::Tensor image_tensor(const ImageBuffer& image, torch::Device device) {
  // from_blob does not copy; every later step is out of place, so the caller's data is safe.
  const torch::Tensor host =
      torch::from_blob(const_cast<float*>(image.data.data()),
                       {1, image.channels, image.height, image.width}, torch::kFloat32);
  return host.to(device);
}

// Maps the image's [black, white] onto the model's range; division first, as LightGlue's /255.
torch::Tensor scale_values(const torch::Tensor& t, const std::array<float, 2>& from,
                           const std::array<float, 2>& to) {
  const torch::Tensor unit = (t - from[0]) / (static_cast<double>(from[1]) - from[0]);
  if (to[0] == 0.f && to[1] == 1.f) return unit;
  return unit * (static_cast<double>(to[1]) - to[0]) + to[0];
}

torch::Tensor gaussian_kernel(double sigma, int64_t size, const torch::TensorOptions& options) {
  const torch::Tensor x = torch::arange(size, options) - static_cast<double>(size / 2);
  const torch::Tensor g = torch::exp(-x.pow(2) / (2.0 * sigma * sigma));
  return g / g.sum();
}

// Blurs along one axis (3: x, 2: y) by correlation with a normalised Gaussian, extending the
// image by reflection as kornia's gaussian_blur2d does (replication where the image is too
// small to reflect, which kornia would refuse).
torch::Tensor blur_axis(const torch::Tensor& t, double sigma, int64_t size, int axis) {
  const int64_t channels = t.size(1), pad = size / 2;
  const torch::Tensor kernel = gaussian_kernel(sigma, size, t.options());
  const torch::Tensor weight = axis == 3 ? kernel.view({1, 1, 1, size}).repeat({channels, 1, 1, 1})
                                         : kernel.view({1, 1, size, 1}).repeat({channels, 1, 1, 1});
  const std::vector<int64_t> pads =
      axis == 3 ? std::vector<int64_t>{pad, pad, 0, 0} : std::vector<int64_t>{0, 0, pad, pad};
  const torch::Tensor padded =
      pad < t.size(axis) ? at::reflection_pad2d(t, pads) : at::replication_pad2d(t, pads);
  const std::vector<int64_t> one{1, 1}, none{0, 0};
  return at::conv2d(padded, weight, {}, /*stride=*/one, /*padding=*/none, /*dilation=*/one,
                    channels);
}

// kornia.geometry.transform.resize(antialias=True): only when shrinking, a Gaussian per axis
// with skimage's sigma = (factor - 1) / 2 and a kernel of 4 sigma (at least 3, odd). An axis that
// is not shrunk gets sigma 0.001 there, an exact identity kernel, so it is skipped here.
torch::Tensor gaussian_antialias(torch::Tensor t, const InputPlan& plan) {
  const double factor_y = static_cast<double>(plan.height) / plan.resized_height;
  const double factor_x = static_cast<double>(plan.width) / plan.resized_width;
  if (std::max(factor_x, factor_y) <= 1.0) return t;
  const auto blur = [&](double factor, int axis) {
    if (factor <= 1.0) return;
    const double sigma = std::max((factor - 1.0) / 2.0, 0.001);
    int64_t size = static_cast<int64_t>(std::max(4.0 * sigma, 3.0));
    if (size % 2 == 0) ++size;
    t = blur_axis(t, sigma, size, axis);
  };
  blur(factor_x, 3);
  blur(factor_y, 2);
  return t;
}

torch::Tensor resize(const torch::Tensor& t, const InputPlan& plan, Antialias antialias) {
  if (plan.resized_width == plan.width && plan.resized_height == plan.height) return t;
  const std::vector<int64_t> size{plan.resized_height, plan.resized_width};
  if (antialias == Antialias::Triangle) return at::_upsample_bilinear2d_aa(t, size, false);
  const torch::Tensor smooth = antialias == Antialias::Gaussian ? gaussian_antialias(t, plan) : t;
  return at::upsample_bilinear2d(smooth, size, false);
}

torch::Tensor pad_input(const torch::Tensor& t, const InputPlan& plan, Padding padding) {
  const int64_t right = plan.input_width - plan.resized_width;
  const int64_t bottom = plan.input_height - plan.resized_height;
  if (right == 0 && bottom == 0) return t;
  const std::vector<int64_t> pads{0, right, 0, bottom};
  return padding == Padding::Zero ? at::constant_pad_nd(t, pads, 0)
                                  : at::replication_pad2d(t, pads);
}

torch::Tensor preprocess(const ImageBuffer& image, const InputPlan& plan,
                         const ModelMetadata& metadata, torch::Device device) {
  torch::Tensor t = scale_values(image_tensor(image, device), image.range, metadata.value_range);
  t = resize(t, plan, metadata.antialias);
  if (t.size(1) == 1 && metadata.channels == 3) t = torch::cat({t, t, t}, 1);
  return pad_input(t, plan, metadata.padding).contiguous();
}

// ---------------------------------------------------------------------------------------------
// Matcher inputs and outputs.

void check_keypoints(const Keypoints& k, const char* name) {
  const std::size_t n = k.size();
  if (k.xy.size() != 2 * n || k.dim <= 0 || k.descriptors.size() != n * k.dim ||
      k.image_size[0] <= 0 || k.image_size[1] <= 0) {
    throw_net_error(NetErrorKind::Usage, "keypoints ", name, " are inconsistent: ", n, " scores, ",
                    k.xy.size(), " coordinates, ", k.descriptors.size(),
                    " descriptor values of dimension ", k.dim, ", image ", k.image_size[0], "x",
                    k.image_size[1]);
  }
}

torch::Tensor host_tensor(const std::vector<float>& values, std::vector<int64_t> shape,
                          torch::Device device) {
  return torch::from_blob(const_cast<float*>(values.data()), shape, torch::kFloat32)
      .to(device)
      .clone();
}

std::vector<torch::Tensor> matcher_inputs(const Keypoints& a, const Keypoints& b,
                                          torch::Device device) {
  const auto n0 = static_cast<int64_t>(a.size()), n1 = static_cast<int64_t>(b.size());
  const std::vector<float> size0{static_cast<float>(a.image_size[0]),
                                 static_cast<float>(a.image_size[1])};
  const std::vector<float> size1{static_cast<float>(b.image_size[0]),
                                 static_cast<float>(b.image_size[1])};
  return {host_tensor(a.xy, {1, n0, 2}, device), host_tensor(a.descriptors, {1, n0, a.dim}, device),
          host_tensor(b.xy, {1, n1, 2}, device), host_tensor(b.descriptors, {1, n1, b.dim}, device),
          host_tensor(size0, {1, 2}, device),    host_tensor(size1, {1, 2}, device)};
}

// Checks the model's matches (indices in range, one-to-one) and keeps score > threshold.
Matches filter_matches(const std::vector<torch::Tensor>& out, std::size_t n0, std::size_t n1,
                       float threshold, const std::string& path) {
  const torch::Tensor pairs = unbatched(out[0], 2), scores = unbatched(out[1], 1);
  if (pairs.dim() != 2 || pairs.size(1) != 2 || pairs.is_floating_point()) {
    bad_output(path, "matches", pairs, "M×2 integer indices");
  }
  if (scores.dim() != 1 || scores.size(0) != pairs.size(0)) bad_output(path, "scores", scores, "M");
  const std::vector<int64_t> index = host_indices(pairs);
  const std::vector<float> score = host_floats(scores);
  std::vector<char> used0(n0, 0), used1(n1, 0);
  Matches result;
  for (std::size_t m = 0; m < score.size(); ++m) {
    const int64_t i = index[2 * m], j = index[2 * m + 1];
    if (i < 0 || j < 0 || i >= static_cast<int64_t>(n0) || j >= static_cast<int64_t>(n1) ||
        used0[i] || used1[j]) {
      throw_net_error(NetErrorKind::Input, path, " returned match (", i, ", ", j, ") for ", n0,
                      " and ", n1, " keypoints; the contract wants one-to-one matches in range");
    }
    used0[i] = used1[j] = 1;
    if (score[m] > threshold) {
      result.pairs.push_back({static_cast<int>(i), static_cast<int>(j)});
      result.scores.push_back(score[m]);
    }
  }
  return result;
}

const std::vector<std::string> kKeypointOutputs{"keypoints", "scores", "descriptors"};
const std::vector<std::string> kMatcherOutputs{"matches", "scores"};

}  // namespace

// -------------------------------------------------------------------------------------------------

struct KeypointModel::Impl {
  std::string path;
  ModelMetadata metadata;
  torch::Device device;
  Network network;
  int max_keypoints;
};

KeypointModel::KeypointModel(const std::string& path, const std::string& device,
                             const KeypointOptions& options) {
  ModelMetadata metadata = read_metadata(path);
  check_role(metadata, ModelRole::Keypoints, path);
  check_architecture(metadata, ModelRole::Keypoints, options.architecture, path);
  const torch::Device where = device_for(device, metadata, path);
  const int cap = options.max_keypoints < 0 ? metadata.max_keypoints : options.max_keypoints;
  Network network = guarded(path, [&] {
    return Network(path, metadata, where, method_for(metadata, ModelRole::Keypoints));
  });
  impl_ = std::make_unique<Impl>(Impl{path, std::move(metadata), where, std::move(network), cap});
}

KeypointModel::~KeypointModel() = default;
KeypointModel::KeypointModel(KeypointModel&&) noexcept = default;
KeypointModel& KeypointModel::operator=(KeypointModel&&) noexcept = default;

Keypoints KeypointModel::run(const ImageBuffer& image, std::span<const float> mask) const {
  const Impl& m = *impl_;
  check_image(image, m.metadata, m.path);
  const InputPlan plan = plan_input(m.metadata, image.width, image.height);
  if (!mask.empty() && mask.size() != static_cast<std::size_t>(image.width) * image.height) {
    throw_net_error(NetErrorKind::Usage, "the mask has ", mask.size(), " values; the ", image.width,
                    "x", image.height, " image needs ", image.width * image.height);
  }
  const RawKeypoints raw = guarded(m.path, [&] {
    const torch::Tensor input = preprocess(image, plan, m.metadata, m.device);
    return keypoint_outputs(m.network.call({input}, kKeypointOutputs), m.metadata, m.path);
  });
  const auto kept = select_keypoints(plan, raw.xy, raw.scores, mask, m.max_keypoints);
  return gather_keypoints(raw, kept, plan);
}

const ModelMetadata& KeypointModel::metadata() const {
  return impl_->metadata;
}
std::string KeypointModel::device() const {
  return impl_->device.str();
}

// -------------------------------------------------------------------------------------------------

struct MatcherModel::Impl {
  std::string path;
  ModelMetadata metadata;
  torch::Device device;
  Network network;
};

MatcherModel::MatcherModel(const std::string& path, const std::string& device,
                           const MatcherOptions& options) {
  ModelMetadata metadata = read_metadata(path);
  check_role(metadata, ModelRole::Matcher, path);
  check_architecture(metadata, ModelRole::Matcher, options.architecture, path);
  const torch::Device where = device_for(device, metadata, path);
  Network network = guarded(path, [&] {
    return Network(path, metadata, where, method_for(metadata, ModelRole::Matcher));
  });
  impl_ = std::make_unique<Impl>(Impl{path, std::move(metadata), where, std::move(network)});
}

MatcherModel::~MatcherModel() = default;
MatcherModel::MatcherModel(MatcherModel&&) noexcept = default;
MatcherModel& MatcherModel::operator=(MatcherModel&&) noexcept = default;

Matches MatcherModel::match(const Keypoints& a, const Keypoints& b, float threshold) const {
  const Impl& m = *impl_;
  if (!std::isfinite(threshold) || threshold < m.metadata.filter_threshold) {
    throw_net_error(NetErrorKind::Usage, "match threshold ", threshold, " is below the ",
                    m.metadata.filter_threshold, " that ", m.path,
                    " already applied (diastereo.json \"filter_threshold\")");
  }
  check_keypoints(a, "a");
  check_keypoints(b, "b");
  if (a.dim != b.dim) {
    throw_net_error(NetErrorKind::Usage, "descriptors of dimension ", a.dim, " and ", b.dim,
                    " cannot be matched");
  }
  if (m.metadata.descriptor_dim > 0 && a.dim != m.metadata.descriptor_dim) {
    throw_net_error(NetErrorKind::Input, m.path, " matches ", m.metadata.descriptor_dim,
                    "-dimensional descriptors (diastereo.json \"descriptor_dim\"), not ", a.dim,
                    "-dimensional ones; were the keypoints made by another model?");
  }
  // A traced LightGlue has no branch for an empty side, and the answer is known anyway.
  if (a.size() == 0 || b.size() == 0) return {};
  return guarded(m.path, [&] {
    const auto out = m.network.call(matcher_inputs(a, b, m.device), kMatcherOutputs);
    return filter_matches(out, a.size(), b.size(), threshold, m.path);
  });
}

const ModelMetadata& MatcherModel::metadata() const {
  return impl_->metadata;
}
std::string MatcherModel::device() const {
  return impl_->device.str();
}

}  // namespace diastereo::match_net
