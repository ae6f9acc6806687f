#include "diastereo/triangulate/options_json.hpp"

namespace diastereo::triangulate {

void read_triangulation_keys(io::JsonSection& s, TriangulationOptions& o,
                             IsolatedPointFilter& filter) {
  s.get("max_epipolar_error_px", o.max_epipolar_error_px);
  s.require(o.max_epipolar_error_px > 0, "max_epipolar_error_px", "positive");
  s.get("border_trim", o.border_trim);
  s.require(o.border_trim >= 0, "border_trim", ">= 0");
  std::optional<std::array<double, 2>> filter_3d;
  s.numbers("filter_3d", filter_3d);
  if (filter_3d) {
    const std::optional<int> count = io::exact_int((*filter_3d)[1]);
    s.require(count && *count >= 1 && (*filter_3d)[0] > 0, "filter_3d",
              "[radius in metres, minimum count: an integer >= 1]");
    filter.radius_m = (*filter_3d)[0];
    filter.min_count = *count;
  }
}

void write_triangulation_keys(const TriangulationOptions& o, const IsolatedPointFilter& filter,
                              nlohmann::json& section) {
  section["max_epipolar_error_px"] = o.max_epipolar_error_px;
  section["border_trim"] = o.border_trim;
  section["filter_3d"] = filter.radius_m > 0 ? nlohmann::json({filter.radius_m, filter.min_count})
                                             : nlohmann::json(nullptr);
}

}  // namespace diastereo::triangulate
