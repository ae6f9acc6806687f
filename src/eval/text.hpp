#pragma once
// Small text helpers the eval sources share (file names and table cells compared caselessly).

#include <algorithm>
#include <cctype>
#include <string>

namespace diastereo::eval::detail {

inline std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace diastereo::eval::detail
