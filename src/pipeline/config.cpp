#include "diastereo/pipeline/config.hpp"

#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/options.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/json_section.hpp"
#include "diastereo/io/options.hpp"
#include "diastereo/rectify/options.hpp"
#include "diastereo/stereo/options.hpp"
#include "diastereo/triangulate/options.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using Section = io::JsonSection;

// "masks": a file name or a {"file", "grow_px", "height"} object, or a list of them.
std::vector<mask::MaskFile> parse_masks(Section& s, const char* key, const fs::path& base) {
  std::vector<mask::MaskFile> masks;
  const json* value = s.find(key);
  if (!value || value->is_null()) return masks;
  const std::string where = s.source() + ": " + s.pointer() + "/" + key;
  if (value->is_string() || value->is_object())  // one mask, not in a list
    return {mask::mask_file_from_json(*value, base, where)};
  if (!value->is_array()) s.fail(key, "a mask file or a list of them");
  for (std::size_t i = 0; i < value->size(); ++i)
    masks.push_back(mask::mask_file_from_json((*value)[i], base, where + "/" + std::to_string(i)));
  return masks;
}

std::vector<ImageEntry> parse_images(Section& top, const fs::path& base) {
  if (!top.has("images") || !top.at("images").is_array() || top.at("images").size() < 2)
    top.fail("images", "a list of at least 2 images");
  std::vector<ImageEntry> images;
  const json& list = top.at("images");
  for (std::size_t i = 0; i < list.size(); ++i) {
    ImageEntry e;
    if (list[i].is_string()) {
      e.image = fs::path(list[i].get<std::string>());
      if (e.image.is_relative()) e.image = base / e.image;
    } else {
      Section s(list[i], "/images/" + std::to_string(i), top.source());
      s.path("image", e.image, base);
      s.path("rpc", e.rpc, base);
      s.get("date", e.date);
      e.masks = parse_masks(s, "masks", base);
      s.check_no_unknown_keys();
      if (e.image.empty()) s.fail("image", "the path of the image");
    }
    images.push_back(e);
  }
  return images;
}

void parse_roi(Section& top, Config& c, const fs::path& base) {
  if (!top.has("roi")) return;
  Section s = top.child("roi");
  if (s.has("geojson")) {
    s.path("geojson", c.roi_geojson, base);
  } else {
    Roi r;
    s.get("x", r.x), s.get("y", r.y), s.get("w", r.w), s.get("h", r.h);
    s.require(r.w > 0 && r.h > 0, "w", "a positive width and height (w, h)");
    // Below this, no tile has the context the matchers need (census, aggregation, a network's
    // receptive field): the DSM would be a few noisy cells, reported as a success.
    s.require(r.w >= 32 && r.h >= 32, "w", "a width and height of at least 32 px (w, h)");
    c.roi = r;
  }
  s.check_no_unknown_keys();
}

void parse_pairs(Section& top, Config& c) {
  if (!top.has("pairs")) return;
  const json& p = top.at("pairs");
  if (p.is_string()) {
    c.pairs = p.get<std::string>();
    if (c.pairs != "reference" && c.pairs != "all" && c.pairs != "synchronic" &&
        c.pairs != "diachronic")
      top.fail("pairs", "\"reference\", \"all\", \"synchronic\", \"diachronic\" or a list");
    return;
  }
  if (!p.is_array() || p.empty()) top.fail("pairs", "a keyword or a list of [left, right]");
  c.pairs = "list";
  for (const json& e : p) {
    if (!e.is_array() || e.size() != 2 || !e[0].is_number_integer() || !e[1].is_number_integer())
      top.fail("pairs", "a list of [left, right] image indices");
    const std::array<int, 2> pair{e[0].get<int>(), e[1].get<int>()};
    const int n = static_cast<int>(c.images.size());
    if (pair[0] < 0 || pair[1] < 0 || pair[0] >= n || pair[1] >= n || pair[0] == pair[1])
      top.fail("pairs", "pairs of two different indices from 0 to " + std::to_string(n - 1));
    c.pair_list.push_back(pair);
  }
}

void parse_matcher(Section s, Config::Matcher& m, const fs::path& base) {
  s.get("method", m.method);
  s.require(m.method == "sgm" || m.method == "monster", "method", "sgm or monster");
  stereo::sgm_options().read(s, m.sgm);
  stereo::monster_options().read(s, m.monster, base);
  s.require(m.method != "monster" || !m.monster.model.empty(), "model",
            "the model file (an export of scripts/export_monster.py) when method is monster");
  s.check_no_unknown_keys();
}

void parse_dsm(Section s, Config::Dsm& d, const fs::path& base) {
  dsm::rasterize_options().read(s, d.raster, base);
  s.get("quicklook", d.quicklook);
  d.raster.masks = parse_masks(s, "masks", base);
  s.check_no_unknown_keys();
}

void parse_dem(Section& top, Config& c, const fs::path& base) {
  top.path("dem", c.dem.file, base);
  if (top.has("dem_vertical") && !top.at("dem_vertical").is_null())
    top.get("dem_vertical", c.dem.vertical);
  // A grid file named relative to the config, like every other path; names stay names.
  if (!c.dem.vertical.empty() && !io::is_dem_datum_name(c.dem.vertical)) {
    const fs::path grid = fs::path(c.dem.vertical).is_relative()
                              ? (base / c.dem.vertical).lexically_normal()
                              : fs::path(c.dem.vertical);
    if (!fs::is_regular_file(grid))
      io::check_dem_vertical(c.dem.vertical, c.source + ": /dem_vertical");
    c.dem.vertical = grid.string();
  }
  if (c.dem.empty() && (!c.dem.vertical.empty() || c.dem_tolerance_m))
    top.fail("dem", "a DEM file when dem_vertical or dem_tolerance_m is given");
}

// A stage's own section: every key it does not read is unknown.
template <class Read>
void parse_section(Section s, Read read) {
  read(s);
  s.check_no_unknown_keys();
}

io::OptionTable<Config> make_config_options() {
  io::OptionTable<Config> t;
  t.field(
      {.key = "synchronic_days",
       .help = "Pairs whose dates are at most this many days apart (day of year) are "
               "synchronic",
       .unit = "days"},
      [](auto& c) -> auto& { return c.synchronic_days; }, io::from_to(0, 182));
  t.field(
      {.key = "dem_anchoring", .help = "Move the heights onto the DEM (with dem)"},
      [](auto& c) -> auto& { return c.dem_anchoring; });
  t.field(
      {.key = "dem_sigma_m",
       .help = "The DEM's height accuracy (1 sigma)",
       .unit = "m",
       .expected = "positive (m)"},
      [](auto& c) -> auto& { return c.dem_sigma_m; }, io::positive());
  t.custom(
      {.key = "dem_tolerance_m",
       .type = io::OptionType::Number,
       .help = "A pair further than this from the DEM fails (null: 3 dem_sigma_m)",
       .unit = "m",
       .expected = "positive (m)",
       .nullable = true},
      [](const Config& c) { return c.dem_tolerance_m ? json(*c.dem_tolerance_m) : json(); },
      [](Config& c, const json& v) {
        c.dem_tolerance_m = v.is_null() ? std::nullopt : std::optional(v.get<double>());
      },
      [](const Config& c) {
        return !c.dem_tolerance_m || (*c.dem_tolerance_m > 0 && std::isfinite(*c.dem_tolerance_m));
      });
  t.field(
      {.key = "bundle_adjust",
       .help = "Tie the images' RPCs first (null: with 3+ images, or 2 and a DEM)"},
      [](auto& c) -> auto& { return c.bundle_adjust; });
  t.field(
      {.key = "bundle_adjusted",
       .help = "The images' RPCs are already tied (by bundle-adjust): skip the stage"},
      [](auto& c) -> auto& { return c.bundle_adjusted; });
  t.field(
      {.key = "threads", .help = "Worker threads (0: all cores)"},
      [](auto& c) -> auto& { return c.threads; }, io::at_least(0));
  t.field(
      {.key = "parallel_units", .help = "Units run at the same time"},
      [](auto& c) -> auto& { return c.parallel_units; }, io::at_least(1));
  return t;
}

io::OptionTable<Config::Tiles> make_tiles_options() {
  io::OptionTable<Config::Tiles> t;
  t.field(
      {.key = "size",
       .help = "Target tile size in reference pixels",
       .unit = "px",
       .expected = "at least 64 px"},
      [](auto& t) -> auto& { return t.size; }, io::at_least(64));
  t.field(
      {.key = "margin",
       .help = "Extra context rectified and matched around each tile",
       .unit = "px"},
      [](auto& t) -> auto& { return t.margin; }, io::at_least(0));
  return t;
}

io::OptionTable<Config::PointCloud> make_point_cloud_options() {
  io::OptionTable<Config::PointCloud> t;
  t.name(
      {.key = "format",
       .help = "Every unit's cloud as ply (binary PLY) or las (LAS 1.4, point format 7, with "
               "the pair index)"},
      [](auto& p) -> auto& { return p.format; }, io::cloud_format_names());
  return t;
}

}  // namespace

const io::OptionTable<Config::PointCloud>& point_cloud_options() {
  return io::table_of<make_point_cloud_options>();
}

const io::OptionTable<Config>& config_options() {
  return io::table_of<make_config_options>();
}

const io::OptionTable<Config::Tiles>& tiles_options() {
  return io::table_of<make_tiles_options>();
}

Config parse_config(const json& doc, const fs::path& base_dir, const std::string& source) {
  Config c;
  c.source = source;
  Section top(doc, "", source);
  const fs::path base =
      fs::absolute(base_dir.empty() ? fs::path(".") : base_dir).lexically_normal();
  c.images = parse_images(top, base);
  parse_roi(top, c, base);
  parse_pairs(top, c);
  top.numbers("altitude_range", c.altitude_range);
  if (c.altitude_range && !((*c.altitude_range)[0] < (*c.altitude_range)[1]))
    top.fail("altitude_range", "[min, max] with min < max");
  // The Earth's surface lies between about −500 m (the Dead Sea, plus the geoid) and 9 km
  // (Everest) above the ellipsoid; a range beyond that is a typo or feet, and would only
  // surface later as an out-of-memory refusal of the matcher.
  if (c.altitude_range && ((*c.altitude_range)[0] < -1000 || (*c.altitude_range)[1] > 10000))
    top.fail("altitude_range", "within [-1000, 10000] m above the ellipsoid");
  config_options().read(top, c, base);
  parse_dem(top, c, base);
  parse_section(top.child("rectification"),
                [&](Section& s) { rectify::rectify_options().read(s, c.rectification, base); });
  parse_matcher(top.child("matcher"), c.matcher, base);
  parse_section(top.child("tiles"), [&](Section& s) { tiles_options().read(s, c.tiles); });
  parse_section(top.child("triangulation"),
                [&](Section& s) { triangulate::triangulate_options().read(s, c.triangulation); });
  parse_dsm(top.child("dsm"), c.dsm, base);
  parse_section(top.child("point_cloud"),
                [&](Section& s) { point_cloud_options().read(s, c.point_cloud); });
  top.path("output", c.output, base);
  if (!top.has("output")) c.output = (base / "out").lexically_normal();
  top.has("schema");  // the resolved config carries these two; they are accepted back
  top.has("comment");
  top.check_no_unknown_keys();
  if (c.triangulation.options.border_trim > c.tiles.margin)
    throw_input_error(source, ": /triangulation/border_trim (", c.triangulation.options.border_trim,
                      ") must not exceed /tiles/margin (", c.tiles.margin,
                      "), or tile borders would lose points");
  return c;
}

Config read_config(const fs::path& path) {
  const std::string text = io::read_file(path);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    throw_input_error(path.string(), ": not valid JSON: ", e.what());
  }
  return parse_config(doc, path.parent_path(), path.string());
}

json to_json(const Config& c) {
  json images = json::array();
  for (const ImageEntry& e : c.images)
    images.push_back({{"image", e.image.string()},
                      {"rpc", io::optional_path_json(e.rpc)},
                      {"date", e.date.empty() ? json(nullptr) : json(e.date)},
                      {"masks", mask::to_json(e.masks)}});
  json roi = nullptr;
  if (c.roi) roi = {{"x", c.roi->x}, {"y", c.roi->y}, {"w", c.roi->w}, {"h", c.roi->h}};
  if (!c.roi_geojson.empty()) roi = {{"geojson", c.roi_geojson.string()}};
  json pairs = c.pairs;
  if (c.pairs == "list") {
    pairs = json::array();
    for (const auto& p : c.pair_list) pairs.push_back({p[0], p[1]});
  }
  json rectification = json::object(), matcher = {{"method", c.matcher.method}};
  rectify::rectify_options().write(c.rectification, rectification);
  stereo::sgm_options().write(c.matcher.sgm, matcher);
  stereo::monster_options().write(c.matcher.monster, matcher);
  json triangulation = json::object(),
       dsm = {{"quicklook", c.dsm.quicklook}, {"masks", mask::to_json(c.dsm.raster.masks)}};
  triangulate::triangulate_options().write(c.triangulation, triangulation);
  dsm::rasterize_options().write(c.dsm.raster, dsm);
  json tiles = json::object(), point_cloud = json::object();
  tiles_options().write(c.tiles, tiles);
  point_cloud_options().write(c.point_cloud, point_cloud);
  json doc = {{"schema", "diastereo.config"},
              {"images", images},
              {"roi", roi},
              {"pairs", pairs},
              {"altitude_range", c.altitude_range ? json(*c.altitude_range) : json(nullptr)},
              {"dem", io::optional_path_json(c.dem.file)},
              {"dem_vertical", c.dem.vertical.empty() ? json(nullptr) : json(c.dem.vertical)},
              {"rectification", rectification},
              {"matcher", matcher},
              {"tiles", tiles},
              {"triangulation", triangulation},
              {"dsm", dsm},
              {"point_cloud", point_cloud},
              {"output", c.output.string()}};
  config_options().write(c, doc);
  // What the rules resolve to, so that a resolved config runs the same without them.
  doc["dem_tolerance_m"] = c.dem.empty() ? json(nullptr) : json(c.dem_tolerance());
  doc["bundle_adjust"] = c.bundle_adjust_on();
  return doc;
}

}  // namespace diastereo::pipeline
