#pragma once
// Assertions on the LibTorch libraries' own exception type (they cannot throw diastereo::Error).

#include <gtest/gtest.h>

#include <string>

#include "diastereo/net/error.hpp"

namespace diastereo::test {

// The NetError `call` throws; a test failure when it throws none.
template <class F>
net::NetError net_error_from(F&& call) {
  try {
    call();
  } catch (const net::NetError& error) {
    return error;
  }
  ADD_FAILURE() << "expected a NetError";
  return net::NetError(net::NetErrorKind::Runtime, "");
}

inline bool mentions(const net::NetError& error, const std::string& text) {
  return std::string(error.what()).find(text) != std::string::npos;
}

}  // namespace diastereo::test
