#include "diastereo/bundle/options.hpp"

#include <algorithm>

namespace diastereo::bundle {
namespace {

using io::OptionType;
using nlohmann::json;

io::OptionTable<BundleJob> make_bundle_options() {
  io::OptionTable<BundleJob> t;
  t.field(
      {.key = "max_keypoints", .help = "Strongest SIFT keypoints per image"},
      [](auto& j) -> auto& { return j.max_keypoints; }, io::at_least(16));
  t.field(
      {.key = "ratio", .help = "Lowe's ratio test", .expected = "in (0, 1]"},
      [](auto& j) -> auto& { return j.ratio; }, [](double r) { return r > 0 && r <= 1; });
  t.field(
      {.key = "epipolar_band_px",
       .help = "Keep tie points within this many pixels of the RPC epipolar lines",
       .unit = "px",
       .former_flags = {"--epipolar-band"}},
      [](auto& j) -> auto& { return j.epipolar_band_px; }, io::positive());
  t.field(
      {.key = "refine", .help = "Refine the tie points by correlation (off: the SIFT positions)"},
      [](auto& j) -> auto& { return j.refine; });
  t.field(
      {.key = "min_outlier_px",
       .help = "The outlier threshold of a round is at least this",
       .unit = "px",
       .on_command_line = false},
      [](auto& j) -> auto& { return j.solve.min_outlier_px; }, io::positive());
  t.custom(
      {.key = "min_tracks",
       .type = OptionType::Integer,
       .help = "Refuse with fewer consistent tracks than this",
       .expected = ">= 1"},
      [](const BundleJob& j) { return json(j.solve.min_tracks); },
      [](BundleJob& j, const json& v) {
        j.solve.min_tracks = static_cast<std::size_t>(std::max(0, v.get<int>()));
      },
      [](const BundleJob& j) { return j.solve.min_tracks >= 1; });
  return t;
}

}  // namespace

const io::OptionTable<BundleJob>& bundle_options() {
  return io::table_of<make_bundle_options>();
}

}  // namespace diastereo::bundle
