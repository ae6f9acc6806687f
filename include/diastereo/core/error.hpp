#pragma once
// The one exception type of the library. Its category decides the exit code of an executable
// (docs/architecture.md §7), so a library function says *what kind* of failure happened and the
// command-line boundary alone turns it into a process status.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace diastereo {

enum class ErrorKind {
  Usage,     // wrong command line or option combination: exit 2
  Input,     // invalid, corrupt or unsupported input data: exit 3
  Resource,  // memory, device or disk: exit 4
  Runtime,   // anything else that went wrong while working: exit 1
};

// The process statuses of docs/architecture.md §7, decided here alone: the executables' single
// catch (cli::Tool::run), the pipeline's unit records and the driver all take them from this.
inline constexpr int kExitOther = 1;     // anything else that went wrong
inline constexpr int kExitUsage = 2;     // ErrorKind::Usage
inline constexpr int kExitInput = 3;     // ErrorKind::Input
inline constexpr int kExitResource = 4;  // ErrorKind::Resource, and std::bad_alloc
inline constexpr int kExitPartial = 5;   // some units of a run failed, the others are kept

int exit_code(ErrorKind kind);
const char* to_string(ErrorKind kind);

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }

 private:
  ErrorKind kind_;
};

// Concatenates any streamable values: messages name the file, the field and what was expected.
template <class... Parts>
std::string cat(Parts&&... parts) {
  std::ostringstream out;
  out.precision(17);
  (out << ... << std::forward<Parts>(parts));
  return out.str();
}

template <class... Parts>
[[noreturn]] void throw_input_error(Parts&&... parts) {
  throw Error(ErrorKind::Input, cat(std::forward<Parts>(parts)...));
}

template <class... Parts>
[[noreturn]] void throw_usage_error(Parts&&... parts) {
  throw Error(ErrorKind::Usage, cat(std::forward<Parts>(parts)...));
}

template <class... Parts>
[[noreturn]] void throw_runtime_error(Parts&&... parts) {
  throw Error(ErrorKind::Runtime, cat(std::forward<Parts>(parts)...));
}

template <class... Parts>
[[noreturn]] void throw_resource_error(Parts&&... parts) {
  throw Error(ErrorKind::Resource, cat(std::forward<Parts>(parts)...));
}

}  // namespace diastereo
