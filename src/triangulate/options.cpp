#include "diastereo/triangulate/options.hpp"

#include <cmath>

namespace diastereo::triangulate {
namespace {

using io::OptionType;
using nlohmann::json;

io::OptionTable<TriangulateJob> make_triangulate_options() {
  io::OptionTable<TriangulateJob> t;
  t.field(
      {.key = "max_epipolar_error_px",
       .help = "Drop points farther than this from their epipolar curve (right-image px)",
       .unit = "px",
       .expected = "positive",
       .former_flags = {"--max-epipolar-error"}},
      [](auto& j) -> auto& { return j.options.max_epipolar_error_px; },
      [](double e) { return e > 0; });
  t.field(
      {.key = "border_trim",
       .help = "Drop N px at every border of the disparity (the paper: 32)",
       .unit = "px"},
      [](auto& j) -> auto& { return j.options.border_trim; }, io::at_least(0));
  // [radius, count], or null for none: the isolated-point filter (s2p's 5 50).
  t.custom(
      {.key = "filter_3d",
       .type = OptionType::Numbers,
       .help = "Remove isolated points: RADIUS_M MIN_COUNT (s2p uses 5 50)",
       .expected = "[radius in metres, minimum count: an integer >= 1]",
       .count = 2,
       .nullable = true},
      [](const TriangulateJob& j) {
        return j.filter.radius_m > 0 ? json{j.filter.radius_m, j.filter.min_count} : json(nullptr);
      },
      [](TriangulateJob& j, const json& v) {
        if (v.is_null()) {
          j.filter.radius_m = 0, j.filter.min_count = 0;
          return;
        }
        j.filter.radius_m = v[0].get<double>();
        const double count = v[1].get<double>();
        // A count that is no whole number >= 1 is left at 0, which the check refuses.
        j.filter.min_count =
            count >= 1 && count <= 1e9 && count == std::floor(count) ? static_cast<int>(count) : 0;
      },
      [](const TriangulateJob& j) {
        return (j.filter.radius_m == 0 && j.filter.min_count == 0) ||
               (j.filter.radius_m > 0 && j.filter.min_count >= 1);
      });
  t.field(
      {.key = "gsd_m",
       .help = "Ground distance between grid neighbours for filter_3d (0: measured)",
       .unit = "m",
       .in_config = false,
       .former_flags = {"--gsd"}},
      [](auto& j) -> auto& { return j.filter.gsd_m; }, io::at_least(0));
  t.field(
      {.key = "height_tolerance_m",
       .help = "Stop the height iteration below this update",
       .unit = "m",
       .in_config = false,
       .former_flags = {"--height-tolerance"}},
      [](auto& j) -> auto& { return j.options.solver.tolerance_m; }, io::positive());
  t.field(
      {.key = "max_iterations", .help = "Height iterations per point at most", .in_config = false},
      [](auto& j) -> auto& { return j.options.solver.max_iterations; }, io::at_least(1));
  t.field(
      {.key = "exact",
       .help = "Solve every pixel through the RPCs (default: interpolate exact epipolar "
               "curves of a 16-px lattice, ~30x faster, same heights to ~1e-4 m)",
       .in_config = false},
      [](auto& j) -> auto& { return j.options.exact; });
  t.name(
      {.key = "format",
       .help = "Point cloud file format: ply (binary PLY) or las (LAS 1.4, point format 7; LAZ "
               "is not supported)",
       .in_config = false},
      [](auto& j) -> auto& { return j.cloud_format; }, io::cloud_format_names());
  t.field(
      {.key = "pair_index",
       .help = "The LAS cloud's pair_index of every point (and its point source ID)",
       .in_config = false},
      [](auto& j) -> auto& { return j.pair_index; }, io::from_to(0, 65535));
  return t;
}

}  // namespace

const io::OptionTable<TriangulateJob>& triangulate_options() {
  return io::table_of<make_triangulate_options>();
}

}  // namespace diastereo::triangulate
