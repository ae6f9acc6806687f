#pragma once
// The LibTorch plumbing every network runner needs (the learned matcher and the stereo
// network): one-line messages from LibTorch errors, turning them into NetErrors, choosing the
// device against where an export was traced, and reading an archive's extra files without
// loading the network. Unlike the other headers here it includes LibTorch, so only runner
// sources use it; their public headers stay free of it.

#include <torch/types.h>

#include <exception>
#include <string>

#include "diastereo/net/error.hpp"

namespace diastereo::net {

// The first line of a LibTorch (c10::Error, without its backtrace) or standard error message.
std::string message_of(const std::exception& error);

// Runs `work`, turning anything but a NetError into one: out of memory is a resource problem,
// the rest a runtime failure of the network named by `context`.
template <class Work>
auto guarded(const std::string& context, Work&& work) {
  try {
    return work();
  } catch (const NetError&) {
    throw;
  } catch (const c10::OutOfMemoryError& error) {
    throw_net_error(NetErrorKind::Resource, context, ": out of memory (", message_of(error), ")");
  } catch (const std::exception& error) {
    throw_net_error(NetErrorKind::Runtime, context, ": ", message_of(error));
  }
}

// `requested` is "auto" (CUDA when there is one and the export allows it), "cpu", "cuda" or
// "cuda:N"; `traced` is the export's diastereo.json "device" ("cpu", "cuda" or "any"). Throws
// NetError: Usage for a bad string, Input when the export cannot run there, Resource when CUDA
// is asked for and absent. `path` names the model in messages.
torch::Device resolve_device(const std::string& requested, const std::string& traced,
                             const std::string& path);

// The extra file `name` of the TorchScript archive `path` ("" when it has none). Throws
// NetError(Input) when the file is not a readable archive.
std::string read_archive_extra(const std::string& path, const std::string& name);

}  // namespace diastereo::net
