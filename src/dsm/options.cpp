#include "diastereo/dsm/options.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace diastereo::dsm {
namespace {

using io::OptionType;
using nlohmann::json;

io::OptionTable<RasterizeJob> make_rasterize_options() {
  io::OptionTable<RasterizeJob> t;
  t.field(
      {.key = "resolution",
       .help = "Cell size in CRS units (ignored with like)",
       .expected = "positive (metres)"},
      [](auto& j) -> auto& { return j.resolution; }, io::positive());
  // An EPSG code or null (the UTM zone of the scene); the tool's --t-srs also takes EPSG:<code>.
  t.custom(
      {.key = "epsg",
       .type = OptionType::Integer,
       .help = "Output CRS as an EPSG code (null: like's, else the first cloud's)",
       .expected = "an EPSG code (or null: UTM of the scene)",
       .nullable = true,
       .on_command_line = false},
      [](const RasterizeJob& j) { return j.t_srs_epsg ? json(j.t_srs_epsg) : json(nullptr); },
      [](RasterizeJob& j, const json& v) { j.t_srs_epsg = v.is_null() ? 0 : v.get<int>(); },
      [](const RasterizeJob& j) { return j.t_srs_epsg >= 0; });
  t.name(
      {.key = "aggregation", .help = "Height of a cell from its points"},
      [](auto& j) -> auto& { return j.accumulate.aggregation; }, aggregation_names());
  t.name(
      {.key = "fusion",
       .help = "Fusion of the pairs: none (all clouds in one raster), median or "
               "average_if_close",
       .former_flags = {"--fuse"}},
      [](auto& j) -> auto& { return j.fusion.method; }, fusion_names());
  t.field(
      {.key = "fusion_threshold",
       .help = "average_if_close: the largest spread of the pairs kept",
       .unit = "m",
       .expected = "positive (metres)"},
      [](auto& j) -> auto& { return j.fusion.close_m; }, io::positive());
  t.field(
      {.key = "register_heights",
       .help = "Remove the pairs' height offsets before fusing them",
       .former_flags = {"!--no-register"}},
      [](auto& j) -> auto& { return j.fusion.register_heights; });
  t.name(
      {.key = "register_level",
       .help = "Level of the fused DSM: consensus (the median of the pairs' levels: no pair "
               "privileged), first (the first pair's) or mean (s2p: the pairs' mean)"},
      [](auto& j) -> auto& { return j.fusion.level; }, level_names());
  t.custom(
      {.key = "bounds",
       .type = OptionType::Numbers,
       .help = "Grid extent XMIN YMIN XMAX YMAX (moved outward to multiples of the "
               "resolution)",
       .expected = "[xmin, ymin, xmax, ymax] with min < max",
       .count = 4,
       .nullable = true},
      [](const RasterizeJob& j) {
        return j.bounds ? json{j.bounds->x_min, j.bounds->y_min, j.bounds->x_max, j.bounds->y_max}
                        : json(nullptr);
      },
      [](RasterizeJob& j, const json& v) {
        if (v.is_null())
          j.bounds.reset();
        else
          j.bounds = Bounds{v[0].get<double>(), v[1].get<double>(), v[2].get<double>(),
                            v[3].get<double>()};
      },
      [](const RasterizeJob& j) {
        return !j.bounds ||
               (j.bounds->x_min < j.bounds->x_max && j.bounds->y_min < j.bounds->y_max);
      });
  t.field(
      {.key = "like", .help = "Use this raster's grid and CRS"},
      [](auto& j) -> auto& { return j.like; });
  t.field(
      {.key = "fill_holes",
       .help = "Fill NaN holes of at most N cells from their lower rim (0: off)",
       .expected = ">= 0 (0: off)"},
      [](auto& j) -> auto& { return j.fill_holes; }, io::at_least(0));
  t.field(
      {.key = "format",
       .help = "Output raster format (GDAL's driver names)",
       .names = io::output_formats(),
       .on_command_line = false},
      [](auto& j) -> auto& { return j.raster_format.format; });
  t.field(
      {.key = "creation_options",
       .help = "GDAL creation options of the output rasters, KEY=VALUE",
       .expected = "a list of \"KEY=VALUE\" strings",
       .on_command_line = false},
      [](auto& j) -> auto& { return j.raster_format.creation_options; },
      [](const std::vector<std::string>& options) {
        return std::all_of(options.begin(), options.end(), io::is_creation_option);
      });
  t.field(
      {.key = "radius",
       .help = "Also put each point in the (2R+1)^2 cells around its own",
       .expected = "from 0 to 100 cells",
       .in_config = false},
      [](auto& j) -> auto& { return j.accumulate.radius; }, io::from_to(0, 100));
  // The mean's Gaussian weight; null (infinity) weighs every point alike (plyflatten's None).
  t.custom(
      {.key = "sigma",
       .type = OptionType::Number,
       .help = "Gaussian weight of the mean, in CRS units (null, none or inf: equal weights)",
       .expected = "positive (CRS units), or null",
       .nullable = true},
      [](const RasterizeJob& j) {
        return std::isfinite(j.accumulate.sigma) ? json(j.accumulate.sigma) : json(nullptr);
      },
      [](RasterizeJob& j, const json& v) {
        j.accumulate.sigma =
            v.is_null() ? std::numeric_limits<double>::infinity() : v.get<double>();
      },
      [](const RasterizeJob& j) { return j.accumulate.sigma > 0; });
  t.field(
      {.key = "memory_limit_mb",
       .help = "Refuse to run above this",
       .unit = "MiB",
       .in_config = false},
      [](auto& j) -> auto& { return j.memory_limit_mb; }, io::positive());
  return t;
}

}  // namespace

const io::OptionTable<RasterizeJob>& rasterize_options() {
  return io::table_of<make_rasterize_options>();
}

}  // namespace diastereo::dsm
