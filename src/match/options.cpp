#include "diastereo/match/options.hpp"

namespace diastereo::match {
namespace {

using io::OptionType;
using nlohmann::json;

io::OptionTable<MatchJob> make_match_options() {
  io::OptionTable<MatchJob> t;
  t.name(
      {.key = "method", .help = "Keypoints and matching"},
      [](auto& j) -> auto& { return j.options.features.method; }, feature_method_names());
  t.field(
      {.key = "model", .help = "Learned model file (disk-lightglue)"},
      [](auto& j) -> auto& { return j.options.learned.model; });
  t.field(
      {.key = "device", .help = "Device of the learned model: auto, cpu, cuda or cuda:N"},
      [](auto& j) -> auto& { return j.options.learned.device; });
  t.custom(
      {.key = "max_keypoints",
       .type = OptionType::Integer,
       .help = "Keep the N strongest keypoints per image (0: all)",
       .expected = ">= 0"},
      [](const MatchJob& j) { return json(j.options.features.max_keypoints); },
      [](MatchJob& j, const json& v) {
        j.options.features.max_keypoints = v.get<int>();
        // The learned matcher's own default (its metadata's) unless a number is given.
        j.options.learned.max_keypoints = v.get<int>() > 0 ? v.get<int>() : -1;
      },
      [](const MatchJob& j) { return j.options.features.max_keypoints >= 0; });
  t.field(
      {.key = "ratio", .help = "Lowe ratio test threshold (>= 1: off)"},
      [](auto& j) -> auto& { return j.options.matching.ratio; }, io::positive());
  t.field(
      {.key = "mutual", .help = "Require mutual nearest neighbours"},
      [](auto& j) -> auto& { return j.options.matching.mutual; });
  t.field(
      {.key = "flann", .help = "Approximate search: FLANN KD-trees (SIFT) or LSH (AKAZE), seeded"},
      [](auto& j) -> auto& { return j.options.matching.flann; });
  t.field(
      {.key = "rpc_filter",
       .help = "Keep matches within rpc_band_px of the epipolar lines the RPCs predict"},
      [](auto& j) -> auto& { return j.options.rpc_filter; });
  t.field(
      {.key = "rpc_band_px",
       .help = "Epipolar band of the RPC filter",
       .unit = "px",
       .former_flags = {"--rpc-band"}},
      [](auto& j) -> auto& { return j.options.rpc.band_px; }, io::positive());
  // The F-RANSAC threshold; 0 (or null) runs no RANSAC.
  t.custom(
      {.key = "ransac_px",
       .type = OptionType::Number,
       .help = "F-RANSAC threshold (0: no RANSAC)",
       .unit = "px",
       .expected = ">= 0",
       .nullable = true,
       .former_flags = {"--ransac"}},
      [](const MatchJob& j) {
        return j.options.ransac ? json(j.options.ransac->threshold_px) : json(nullptr);
      },
      [](MatchJob& j, const json& v) {
        const double px = v.is_null() ? 0.0 : v.get<double>();
        if (px == 0) {
          j.options.ransac.reset();
          return;
        }
        if (!j.options.ransac) j.options.ransac = RansacOptions{};
        j.options.ransac->threshold_px = px;
      },
      [](const MatchJob& j) { return !j.options.ransac || j.options.ransac->threshold_px > 0; });
  t.custom(
      {.key = "match_threshold",
       .type = OptionType::Number,
       .help = "disk-lightglue: keep matches whose LightGlue score exceeds this "
               "(LightGlue's filter_threshold)",
       .expected = "in [0, 1]"},
      [](const MatchJob& j) { return json(double(j.options.learned.threshold)); },
      [](MatchJob& j, const json& v) {
        j.options.learned.threshold = static_cast<float>(v.get<double>());
      },
      [](const MatchJob& j) {
        return j.options.learned.threshold >= 0 && j.options.learned.threshold <= 1;
      });
  return t;
}

io::OptionTable<PairScreenOptions> make_pair_screen_options() {
  io::OptionTable<PairScreenOptions> t;
  t.field(
      {.key = "max_days",
       .help = "Circular day-of-year distance above which a pair is diachronic",
       .unit = "days"},
      [](auto& o) -> auto& { return o.max_days; }, io::from_to(0, 182));
  t.field(
      {.key = "min_matches", .help = "SIFT match count of the hard-pair screen"},
      [](auto& o) -> auto& { return o.min_matches; }, io::at_least(0));
  t.name(
      {.key = "screen",
       .help = "test: synchronic >= min, diachronic < min; train: only diachronic < min; none"},
      [](auto& o) -> auto& { return o.rule; }, screen_rule_names());
  t.field(
      {.key = "ratio", .help = "Lowe ratio of the match count"},
      [](auto& o) -> auto& { return o.matching.matching.ratio; }, io::positive());
  t.custom(
      {.key = "ransac_px",
       .type = OptionType::Number,
       .help = "F-RANSAC threshold of the match count",
       .unit = "px",
       .expected = "positive",
       .former_flags = {"--ransac"}},
      [](const PairScreenOptions& o) { return json(o.matching.ransac->threshold_px); },
      [](PairScreenOptions& o, const json& v) {
        o.matching.ransac->threshold_px = v.get<double>();
      },
      [](const PairScreenOptions& o) { return o.matching.ransac->threshold_px > 0; });
  return t;
}

}  // namespace

const io::OptionTable<PairScreenOptions>& pair_screen_options() {
  return io::table_of<make_pair_screen_options>();
}

const io::OptionTable<MatchJob>& match_options() {
  return io::table_of<make_match_options>();
}

}  // namespace diastereo::match
