#pragma once
// The tests' names for the exact correspondences of a synthetic pair (gt/synthetic_truth.hpp).

#include "diastereo/gt/synthetic_truth.hpp"

namespace diastereo::test {

using gt::exact_correspondences;
using gt::true_rpc;
using gt::Truth;

}  // namespace diastereo::test
