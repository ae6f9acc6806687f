#pragma once
// The stereo tests' names for the exact disparity of a synthetic pair and its scoring
// (gt/synthetic_truth.hpp).

#include "diastereo/gt/synthetic_truth.hpp"
#include "support/synthetic_truth.hpp"

namespace diastereo::stereo::test {

using gt::Accuracy;
using gt::accuracy;
using gt::disparity_truth;
using gt::DisparityTruth;
using gt::occluded_nan_fraction;
using gt::sample_bilinear;
using gt::TruthSample;

}  // namespace diastereo::stereo::test
