#pragma once
// lightglue-match as a library call: reads the two images (or a left window and the right
// window that sees it), matches them with any method, learned ones included, and writes the
// match file with its sidecar fields, the optional drawing and, for the learned method, the
// keypoints. The executable is a thin shell over run_lightglue_match.

#include <filesystem>
#include <optional>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/geometry.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/match/matcher.hpp"

namespace diastereo::match {

struct MatchJob {
  std::filesystem::path left, right;
  std::filesystem::path output;    // .json, or .csv with a .json sidecar beside
  bool csv = false;                // CSV asked for explicitly: the output must end in .csv
  std::optional<Window> roi;       // a window of the left image; the right one follows
  PairMatchOptions options;        // the method (features.method) and every stage's settings
  std::filesystem::path png;       // also draw the matches here
  std::filesystem::path features;  // learned method: its keypoints and descriptors as JSON
};

// Runs the job and returns what it found (the file is written last, atomically). Errors: Usage
// (options, a window outside the images), Input (images, RPCs the filter needs, the model),
// Resource (device).
MatchResult run_lightglue_match(const MatchJob& job, const io::Provenance& provenance,
                                const Execution& execution = {});

}  // namespace diastereo::match
