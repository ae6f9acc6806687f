#pragma once
// The exception type of the learned-matching library. The library depends only on LibTorch and
// the standard library (docs/architecture.md §2), so it cannot throw diastereo::Error; its kinds
// mirror diastereo::ErrorKind one to one and the caller maps them (the kind decides the exit
// code of an executable, docs/architecture.md §7).

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace diastereo::net {

enum class NetErrorKind {
  Usage,     // wrong arguments: bad device string, mask of the wrong size, threshold too low
  Input,     // the model file or the image does not fit: missing, corrupt, metadata mismatch
  Resource,  // CUDA asked for but absent, out of memory
  Runtime,   // the network failed while running
};

class NetError : public std::runtime_error {
 public:
  NetError(NetErrorKind kind, const std::string& message)
      : std::runtime_error(message), kind_(kind) {}
  NetErrorKind kind() const { return kind_; }

 private:
  NetErrorKind kind_;
};

// Throws a NetError whose message is the concatenation of `parts` (any streamable values).
template <class... Parts>
[[noreturn]] void throw_net_error(NetErrorKind kind, Parts&&... parts) {
  std::ostringstream out;
  out.precision(9);
  (out << ... << std::forward<Parts>(parts));
  throw NetError(kind, out.str());
}

}  // namespace diastereo::net
