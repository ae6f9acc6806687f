#pragma once
// The tests' names for eval/dsm_comparison.hpp.

#include "diastereo/eval/dsm_comparison.hpp"

namespace diastereo::test {

using Comparison = eval::DsmComparison;
using eval::compare_dsms;

}  // namespace diastereo::test
