// LibTorch plumbing shared by the network runners (include/diastereo/net/torch_support.hpp).
#include "diastereo/net/torch_support.hpp"

#include <ATen/Context.h>
#include <c10/util/Exception.h>
#include <caffe2/serialize/inline_container.h>
#include <torch/cuda.h>
#include <torch/version.h>

#include <charconv>

namespace diastereo::net {
namespace {

std::string first_line(const std::string& text) {
  return text.substr(0, text.find('\n'));
}

struct DeviceRequest {
  enum class Kind { Auto, Cpu, Cuda } kind = Kind::Auto;
  int index = 0;
};

DeviceRequest parse_device(const std::string& text) {
  if (text == "auto") return {DeviceRequest::Kind::Auto, 0};
  if (text == "cpu") return {DeviceRequest::Kind::Cpu, 0};
  if (text == "cuda") return {DeviceRequest::Kind::Cuda, 0};
  if (text.rfind("cuda:", 0) == 0 && text.size() > 5) {
    int index = 0;
    const char* first = text.data() + 5;
    const char* last = text.data() + text.size();
    const auto [end, error] = std::from_chars(first, last, index);
    if (error == std::errc() && end == last && index >= 0) {
      return {DeviceRequest::Kind::Cuda, index};
    }
  }
  throw_net_error(NetErrorKind::Usage, "device must be auto, cpu, cuda or cuda:N, not \"", text,
                  "\"");
}

[[noreturn]] void refuse_traced_device(const std::string& path, const std::string& traced,
                                       const std::string& wanted) {
  throw_net_error(NetErrorKind::Input, path, " was exported for ", traced,
                  " (diastereo.json \"device\"), and a trace only runs where it was made; run "
                  "it on ",
                  traced, " or export it again for ", wanted);
}

torch::Device cuda_device(int index, const std::string& path) {
  if (!torch::cuda::is_available()) {
    throw_net_error(NetErrorKind::Resource, path, ": CUDA was asked for, but LibTorch ",
                    TORCH_VERSION, " sees no CUDA device");
  }
  const auto count = static_cast<int>(torch::cuda::device_count());
  if (index >= count) {
    throw_net_error(NetErrorKind::Resource, path, ": CUDA device ", index,
                    " was asked for, but there are only ", count);
  }
  // Convolution algorithms chosen by benchmarking differ from run to run; results must not.
  at::globalContext().setBenchmarkCuDNN(false);
  at::globalContext().setDeterministicCuDNN(true);
  return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(index));
}

// The TorchScript interpreter opens with a generic line and a Python-style traceback; the
// cause ("RuntimeError: The size of tensor a ...") is its last line.
std::string summary(const std::string& text) {
  if (text.find("failed in the TorchScript interpreter") == std::string::npos)
    return first_line(text);
  const std::size_t end = text.find_last_not_of(" \n");
  if (end == std::string::npos) return first_line(text);
  const std::size_t newline = text.rfind('\n', end);
  const std::size_t start = newline == std::string::npos ? 0 : newline + 1;
  return text.substr(start, end + 1 - start);
}

}  // namespace

std::string message_of(const std::exception& error) {
  if (const auto* c10_error = dynamic_cast<const c10::Error*>(&error)) {
    return summary(c10_error->what_without_backtrace());
  }
  return summary(error.what());
}

torch::Device resolve_device(const std::string& requested, const std::string& traced,
                             const std::string& path) {
  const DeviceRequest request = parse_device(requested);
  if (request.kind == DeviceRequest::Kind::Auto) {
    if (traced == "cpu" || (traced == "any" && !torch::cuda::is_available())) {
      return torch::Device(torch::kCPU);
    }
    return cuda_device(0, path);
  }
  if (request.kind == DeviceRequest::Kind::Cpu) {
    if (traced == "cuda") refuse_traced_device(path, "cuda", "cpu");
    return torch::Device(torch::kCPU);
  }
  if (traced == "cpu") refuse_traced_device(path, "cpu", "cuda");
  return cuda_device(request.index, path);
}

std::string read_archive_extra(const std::string& path, const std::string& name) {
  try {
    caffe2::serialize::PyTorchStreamReader reader(path);
    if (!reader.hasRecord("extra/" + name)) return {};
    auto [data, size] = reader.getRecord("extra/" + name);
    return std::string(static_cast<const char*>(data.get()), size);
  } catch (const c10::Error& error) {
    throw_net_error(NetErrorKind::Input, path, " is not a readable TorchScript archive (",
                    first_line(error.what_without_backtrace()), ")");
  }
}

}  // namespace diastereo::net
