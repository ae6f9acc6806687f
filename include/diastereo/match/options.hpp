#pragma once
// The sparse matcher's options, declared once each (io/options.hpp): lightglue-match's and
// pair-classify's flags and their outputs' params come from these tables.

#include "diastereo/io/options.hpp"
#include "diastereo/match/lightglue_match.hpp"
#include "diastereo/match/pair_classify.hpp"

namespace diastereo::match {

const io::OptionTable<MatchJob>& match_options();

// pair-classify's screen: the day threshold, the match count and the count's matcher settings.
const io::OptionTable<PairScreenOptions>& pair_screen_options();

}  // namespace diastereo::match
