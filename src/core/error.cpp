#include "diastereo/core/error.hpp"

namespace diastereo {

int exit_code(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Usage: return 2;
    case ErrorKind::Input: return 3;
    case ErrorKind::Resource: return 4;
    case ErrorKind::Runtime: return 1;
  }
  return 1;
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
