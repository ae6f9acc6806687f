#include "diastereo/pipeline/config.hpp"

#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/options_json.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/json_section.hpp"
#include "diastereo/rectify/options_json.hpp"
#include "diastereo/stereo/options_json.hpp"
#include "diastereo/triangulate/options_json.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using Section = io::JsonSection;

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
  stereo::read_sgm_keys(s, m.sgm);
  stereo::read_monster_keys(s, m.monster, base);
  s.require(m.method != "monster" || !m.monster.model.empty(), "model",
            "the model file (an export of scripts/export_monster.py) when method is monster");
  s.check_no_unknown_keys();
}

void parse_tiles(Section s, Config::Tiles& t) {
  s.get("size", t.size);
  s.require(t.size >= 64, "size", "at least 64 px");
  s.get("margin", t.margin);
  s.require(t.margin >= 0, "margin", ">= 0");
  s.check_no_unknown_keys();
}

void parse_dsm(Section s, Config::Dsm& d, const fs::path& base) {
  dsm::read_rasterize_keys(s, d.raster, base);
  s.get("quicklook", d.quicklook);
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
  top.get("dem_anchoring", c.dem_anchoring);
  top.get("dem_sigma_m", c.dem_sigma_m);
  top.require(c.dem_sigma_m > 0 && std::isfinite(c.dem_sigma_m), "dem_sigma_m", "positive (m)");
  if (top.has("dem_tolerance_m") && !top.at("dem_tolerance_m").is_null()) {
    double t = 0;
    top.get("dem_tolerance_m", t);
    top.require(t > 0 && std::isfinite(t), "dem_tolerance_m", "positive (m)");
    c.dem_tolerance_m = t;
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

}  // namespace

Config parse_config(const json& doc, const fs::path& base_dir, const std::string& source) {
  Config c;
  c.source = source;
  Section top(doc, "", source);
  const fs::path base =
      fs::absolute(base_dir.empty() ? fs::path(".") : base_dir).lexically_normal();
  c.images = parse_images(top, base);
  parse_roi(top, c, base);
  parse_pairs(top, c);
  top.get("synchronic_days", c.synchronic_days);
  top.numbers("altitude_range", c.altitude_range);
  if (c.altitude_range && !((*c.altitude_range)[0] < (*c.altitude_range)[1]))
    top.fail("altitude_range", "[min, max] with min < max");
  // The Earth's surface lies between about −500 m (the Dead Sea, plus the geoid) and 9 km
  // (Everest) above the ellipsoid; a range beyond that is a typo or feet, and would only
  // surface later as an out-of-memory refusal of the matcher.
  if (c.altitude_range && ((*c.altitude_range)[0] < -1000 || (*c.altitude_range)[1] > 10000))
    top.fail("altitude_range", "within [-1000, 10000] m above the ellipsoid");
  parse_dem(top, c, base);
  if (top.has("bundle_adjust") && !top.at("bundle_adjust").is_null()) {
    bool on = false;
    top.get("bundle_adjust", on);
    c.bundle_adjust = on;
  }
  parse_section(top.child("rectification"),
                [&](Section& s) { rectify::read_rectify_keys(s, c.rectification, base); });
  parse_matcher(top.child("matcher"), c.matcher, base);
  parse_tiles(top.child("tiles"), c.tiles);
  parse_section(top.child("triangulation"), [&](Section& s) {
    triangulate::read_triangulation_keys(s, c.triangulation.options, c.triangulation.filter);
  });
  parse_dsm(top.child("dsm"), c.dsm, base);
  top.path("output", c.output, base);
  if (!top.has("output")) c.output = (base / "out").lexically_normal();
  top.get("threads", c.threads);
  top.get("parallel_units", c.parallel_units);
  if (c.parallel_units < 1) top.fail("parallel_units", ">= 1");
  top.get("bundle_adjusted", c.bundle_adjusted);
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
                      {"date", e.date.empty() ? json(nullptr) : json(e.date)}});
  json roi = nullptr;
  if (c.roi) roi = {{"x", c.roi->x}, {"y", c.roi->y}, {"w", c.roi->w}, {"h", c.roi->h}};
  if (!c.roi_geojson.empty()) roi = {{"geojson", c.roi_geojson.string()}};
  json pairs = c.pairs;
  if (c.pairs == "list") {
    pairs = json::array();
    for (const auto& p : c.pair_list) pairs.push_back({p[0], p[1]});
  }
  json rectification = json::object(), matcher = {{"method", c.matcher.method}};
  rectify::write_rectify_keys(c.rectification, rectification);
  stereo::write_sgm_keys(c.matcher.sgm, matcher);
  stereo::write_monster_keys(c.matcher.monster, matcher);
  json triangulation = json::object(), dsm = {{"quicklook", c.dsm.quicklook}};
  triangulate::write_triangulation_keys(c.triangulation.options, c.triangulation.filter,
                                        triangulation);
  dsm::write_rasterize_keys(c.dsm.raster, dsm);
  return {{"schema", "diastereo.config"},
          {"images", images},
          {"roi", roi},
          {"pairs", pairs},
          {"synchronic_days", c.synchronic_days},
          {"altitude_range", c.altitude_range ? json(*c.altitude_range) : json(nullptr)},
          {"dem", io::optional_path_json(c.dem.file)},
          {"dem_vertical", c.dem.vertical.empty() ? json(nullptr) : json(c.dem.vertical)},
          {"dem_anchoring", c.dem_anchoring},
          {"dem_sigma_m", c.dem_sigma_m},
          {"dem_tolerance_m", c.dem.empty() ? json(nullptr) : json(c.dem_tolerance())},
          {"bundle_adjust", c.bundle_adjust_on()},
          {"bundle_adjusted", c.bundle_adjusted},
          {"rectification", rectification},
          {"matcher", matcher},
          {"tiles", {{"size", c.tiles.size}, {"margin", c.tiles.margin}}},
          {"triangulation", triangulation},
          {"dsm", dsm},
          {"output", c.output.string()},
          {"threads", c.threads},
          {"parallel_units", c.parallel_units}};
}

}  // namespace diastereo::pipeline
