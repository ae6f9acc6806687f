#pragma once
// Pair labelling as in the paper's data preparation (docs/design/evaluation.md §2,
// docs/design/rectification.md §5.5): the label comes from the acquisition dates (circular
// day-of-year distance > 30 days: diachronic), and the OpenCV SIFT inlier count is the hard-pair
// screen (diachronic test pairs need < 40 matches, synchronic ones >= 40); a pair that fails its
// screen is discarded, not relabelled.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/dates.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/match/matcher.hpp"

namespace diastereo::match {

// Which screen the match count applies (docs/design/evaluation.md §2.3).
enum class ScreenRule {
  Test,   // synchronic: d <= max_days and matches >= min; diachronic: d > max_days and < min
  Train,  // synchronic: d <= max_days; diachronic: d > max_days and matches < min
  None,   // dates only; the count is still reported
};
const NameTable<ScreenRule>& screen_rule_names();  // test, train, none
inline const char* to_string(ScreenRule rule) {
  return screen_rule_names().name(rule).c_str();
}

enum class PairLabel { Synchronic, Diachronic, Discarded };
const NameTable<PairLabel>& pair_label_names();  // synchronic, diachronic, discarded
inline const char* to_string(PairLabel label) {
  return pair_label_names().name(label).c_str();
}

// The paper's count: OpenCV SIFT at its defaults, FLANN KD-tree (5 trees, 50 checks), ratio 0.6,
// no mutual check, F-RANSAC at 0.3 px (the count is 0 when RANSAC cannot run, < 8 matches).
PairMatchOptions screening_match_options();

struct PairScreenOptions {
  int max_days = 30;     // d > max_days: diachronic
  int min_matches = 40;  // MAXIMUM_SIFT_MATCHES
  ScreenRule rule = ScreenRule::Test;
  PairMatchOptions matching = screening_match_options();
};

PairLabel label_pair(int days, int sift_matches, const PairScreenOptions& options);

// Index pairs into an image list: every unordered pair (i < j, in list order), or the list
// taken two by two (Error(Usage) for an odd count).
std::vector<std::pair<std::size_t, std::size_t>> all_pairs(std::size_t count);
std::vector<std::pair<std::size_t, std::size_t>> consecutive_pairs(std::size_t count);

struct PairRow {
  std::string left, right;  // as given
  int days = 0;
  int sift_matches = 0;
  PairLabel label = PairLabel::Discarded;
  friend bool operator==(const PairRow&, const PairRow&) = default;
};

// Matches every pair once; each image's features are computed once and dropped after the last
// pair that needs them. `dates[i]` belongs to `images[i]`.
std::vector<PairRow> classify_pairs(const std::vector<std::string>& images,
                                    const std::vector<io::CalendarDate>& dates,
                                    const std::vector<std::pair<std::size_t, std::size_t>>& pairs,
                                    const PairScreenOptions& options,
                                    const Execution& execution = {});

// "left,right,days,sift_matches,label" and one line per row (fields quoted where needed).
std::string pair_rows_csv(const std::vector<PairRow>& rows);

// Pairs listed in a CSV with the header "left,right", as index pairs into `images` (names are
// matched as written, then by file name). Images that are not yet in the list are appended.
std::vector<std::pair<std::size_t, std::size_t>> read_pairs_csv(const std::filesystem::path& path,
                                                                std::vector<std::string>& images);

// pair-classify's job: the images (or a pair file), where their dates come from, the screen.
struct PairClassifyJob {
  std::vector<std::string> images;
  std::filesystem::path output;      // the CSV; its sidecar is beside it
  std::string pairs = "all";         // all: every unordered pair; given: two by two
  std::filesystem::path pair_file;   // CSV left,right (implies given)
  std::filesystem::path dates_file;  // CSV image,datetime, over the images' own dates
  PairScreenOptions screen;
};

// Resolves the pairs and each image's date (the dates file, a DigitalGlobe .IMD beside it,
// NITF_IDATIM or TIFFTAG_DATETIME), classifies the pairs and writes the CSV and its sidecar;
// returns the sidecar. Errors: Usage (fewer than 2 images), Input (an image without a date, a
// bad pair or dates file).
nlohmann::json run_pair_classify(const PairClassifyJob& job, const io::Provenance& provenance,
                                 const Execution& execution = {});

}  // namespace diastereo::match
