#pragma once
// A picture of a match list for a person to look at: both chips side by side (robust 8-bit
// stretch), a line per match between its two ends.

#include <filesystem>

#include "diastereo/core/image.hpp"
#include "diastereo/match/matcher.hpp"

namespace diastereo::match {

struct DrawOptions {
  int max_side = 4096;  // scale the picture down (never up) to this longer side, in pixels
  // Draw at most this many matches, evenly spread over the list (thousands of lines hide the
  // images); 0 = all.
  std::size_t max_lines = 400;
};

// RGB, left chip at the left, right chip beside it, top-aligned. Match coordinates are
// full-image ones and are drawn relative to each chip's origin.
ImageU8 draw_matches(const MatchImage& left, const MatchImage& right, const Matches& matches,
                     const DrawOptions& options = {});

// draw_matches written as a PNG, atomically.
void write_match_png(const std::filesystem::path& path, const MatchImage& left,
                     const MatchImage& right, const Matches& matches,
                     const DrawOptions& options = {});

}  // namespace diastereo::match
