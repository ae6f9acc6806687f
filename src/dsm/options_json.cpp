#include "diastereo/dsm/options_json.hpp"

#include <algorithm>

namespace diastereo::dsm {

using nlohmann::json;

void read_rasterize_keys(io::JsonSection& s, RasterizeJob& job, const std::filesystem::path& base) {
  s.get("resolution", job.resolution);
  s.require(job.resolution > 0, "resolution", "positive (metres)");
  s.get("epsg", job.t_srs_epsg);
  s.require(job.t_srs_epsg >= 0, "epsg", "an EPSG code (or null: UTM of the scene)");
  std::string aggregation = to_string(job.accumulate.aggregation);
  s.get("aggregation", aggregation);
  s.require_known_name("aggregation", aggregation, parse_aggregation);
  job.accumulate.aggregation = parse_aggregation(aggregation);
  std::string fusion = to_string(job.fusion.method);
  s.get("fusion", fusion);
  s.require_known_name("fusion", fusion, parse_fusion);
  job.fusion.method = parse_fusion(fusion);
  s.get("fusion_threshold", job.fusion.close_m);
  s.require(job.fusion.close_m > 0, "fusion_threshold", "positive (metres)");
  s.get("register_heights", job.fusion.register_heights);
  std::string level = to_string(job.fusion.level);
  s.get("register_level", level);
  s.require_known_name("register_level", level, parse_level);
  job.fusion.level = parse_level(level);
  std::optional<std::array<double, 4>> bounds;
  s.numbers("bounds", bounds);
  if (bounds) {
    const auto& b = *bounds;
    s.require(b[0] < b[2] && b[1] < b[3], "bounds", "[xmin, ymin, xmax, ymax] with min < max");
    job.bounds = Bounds{b[0], b[1], b[2], b[3]};
  }
  s.path("like", job.like, base);
  s.get("fill_holes", job.fill_holes);
  s.require(job.fill_holes >= 0, "fill_holes", ">= 0 (0: off)");
  s.get("format", job.raster_format.format);
  s.require(std::ranges::find(io::output_formats(), job.raster_format.format) !=
                io::output_formats().end(),
            "format", "\"COG\" or \"GTiff\"");
  s.get("creation_options", job.raster_format.creation_options);
  for (const std::string& option : job.raster_format.creation_options)
    s.require(option.find('=') != std::string::npos && option.front() != '=', "creation_options",
              "a list of \"KEY=VALUE\" strings");
}

void write_rasterize_keys(const RasterizeJob& job, json& section) {
  section["resolution"] = job.resolution;
  section["epsg"] = job.t_srs_epsg ? json(job.t_srs_epsg) : json(nullptr);
  section["aggregation"] = to_string(job.accumulate.aggregation);
  section["fusion"] = to_string(job.fusion.method);
  section["fusion_threshold"] = job.fusion.close_m;
  section["register_heights"] = job.fusion.register_heights;
  section["register_level"] = to_string(job.fusion.level);
  section["bounds"] =
      job.bounds
          ? json({job.bounds->x_min, job.bounds->y_min, job.bounds->x_max, job.bounds->y_max})
          : json(nullptr);
  section["like"] = io::optional_path_json(job.like);
  section["fill_holes"] = job.fill_holes;
  section["format"] = job.raster_format.format;
  section["creation_options"] = job.raster_format.creation_options;
}

}  // namespace diastereo::dsm
