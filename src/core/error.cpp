#include "diastereo/core/error.hpp"

namespace diastereo {

int exit_code(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Usage: return kExitUsage;
    case ErrorKind::Input: return kExitInput;
    case ErrorKind::Resource: return kExitResource;
    case ErrorKind::Runtime: return kExitOther;
  }
  return kExitOther;
}

const char* to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Usage: return "usage";
    case ErrorKind::Input: return "input";
    case ErrorKind::Resource: return "resource";
    case ErrorKind::Runtime: return "runtime";
  }
  return "runtime";
}

}  // namespace diastereo
