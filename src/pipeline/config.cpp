#include "diastereo/pipeline/config.hpp"

#include <set>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/accumulate.hpp"
#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/match/features.hpp"
#include "diastereo/rectify/warp.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Reads one JSON object strictly: every key must be known, every value of the right type.
class Section {
 public:
  Section(const json& doc, std::string pointer, const std::string& source)
      : doc_(doc), pointer_(std::move(pointer)), source_(source) {
    if (!doc_.is_object()) fail("", "an object");
  }
  ~Section() = default;

  bool has(const char* key) {
    known_.insert(key);
    return doc_.contains(key) && !doc_.at(key).is_null();
  }
  template <class T>
  void get(const char* key, T& value) {
    if (!has(key)) return;
    const json& v = doc_.at(key);
    try {
      if constexpr (std::is_same_v<T, bool>) {
        if (!v.is_boolean()) fail(key, "true or false");
      } else if constexpr (std::is_integral_v<T>) {
        if (!v.is_number_integer()) fail(key, "an integer");
      } else if constexpr (std::is_floating_point_v<T>) {
        if (!v.is_number()) fail(key, "a number");
      } else if constexpr (std::is_same_v<T, std::string>) {
        if (!v.is_string()) fail(key, "a string");
      }
      value = v.get<T>();
    } catch (const json::exception&) {
      fail(key, "a value of another type");
    }
  }
  void path(const char* key, fs::path& value, const fs::path& base) {
    std::string text;
    get(key, text);
    if (!text.empty())
      value = (fs::path(text).is_absolute() ? fs::path(text) : base / text).lexically_normal();
  }
  const json& at(const char* key) {
    known_.insert(key);
    return doc_.at(key);
  }
  Section child(const char* key) {
    known_.insert(key);
    static const json empty = json::object();
    return Section(doc_.contains(key) && !doc_.at(key).is_null() ? doc_.at(key) : empty,
                   pointer_ + "/" + key, source_);
  }
  void check_no_unknown_keys() const {
    for (const auto& [key, value] : doc_.items())
      if (!known_.count(key))
        throw_input_error(source_, ": unknown key ", pointer_, "/", key,
                          " (docs/config.md lists the keys)");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& expected) const {
    throw_input_error(source_, ": ", pointer_, key.empty() ? "" : "/", key, " must be ", expected);
  }
  const std::string& source() const { return source_; }

 private:
  const json& doc_;
  std::string pointer_;
  const std::string& source_;
  std::set<std::string> known_;
};

void require(bool ok, Section& s, const char* key, const std::string& expected) {
  if (!ok) s.fail(key, expected);
}

// A name whose list its stage owns: checked by that stage's parser (which throws Error(Usage)
// naming the accepted values), reported at the config key.
template <class Parse>
void require_known_name(Section& s, const char* key, const std::string& value, Parse parse) {
  try {
    parse(value);
  } catch (const Error& e) {
    s.fail(key, std::string("a name its stage knows (") + e.what() + ")");
  }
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
    require(r.w > 0 && r.h > 0, s, "w", "a positive width and height (w, h)");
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

template <std::size_t N>
void fixed_array(Section& s, const char* key, std::optional<std::array<double, N>>& out) {
  if (!s.has(key)) return;
  const json& v = s.at(key);
  if (!v.is_array() || v.size() != N) s.fail(key, "a list of " + std::to_string(N) + " numbers");
  std::array<double, N> a{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!v[i].is_number()) s.fail(key, "a list of " + std::to_string(N) + " numbers");
    a[i] = v[i].get<double>();
  }
  out = a;
}

void parse_rectification(Section s, Config::Rectification& r, const fs::path& base) {
  s.get("matcher", r.matcher);
  require_known_name(s, "matcher", r.matcher, match::feature_method_from_string);
  s.path("model", r.model, base);
  s.get("warp", r.warp);
  require_known_name(s, "warp", r.warp, rectify::parse_warp_mode);
  s.get("margin_px", r.margin_px);
  s.get("quantile", r.quantile);
  s.get("vertical_gate_px", r.vertical_gate_px);
  s.get("min_matches", r.min_matches);
  s.get("survey_max_pixels", r.survey_max_pixels);
  require(r.survey_max_pixels >= 1e4, s, "survey_max_pixels", "a number >= 10000");
  s.get("row_band_px", r.row_band_px);
  require(r.row_band_px >= 0, s, "row_band_px", "a number >= 0 (0: no band)");
  s.check_no_unknown_keys();
}

void parse_matcher(Section s, Config::Matcher& m, const fs::path& base) {
  s.get("method", m.method);
  require(m.method == "sgm" || m.method == "monster", s, "method", "sgm or monster");
  s.get("paths", m.sgm.paths);
  s.get("mgm", m.sgm.mgm);
  std::optional<std::array<double, 2>> census;
  fixed_array(s, "census", census);
  if (census) m.sgm.census = {int((*census)[0]), int((*census)[1])};
  s.get("p1", m.sgm.p1);
  s.get("p2", m.sgm.p2);
  s.path("model", m.model, base);
  require(m.method != "monster" || !m.model.empty(), s, "model",
          "the model file (an export of scripts/export_monster.py) when method is monster");
  s.get("device", m.device);
  s.get("precision", m.precision);
  s.get("memory_limit_mb", m.sgm.memory_limit_mb);
  require(m.sgm.memory_limit_mb > 0, s, "memory_limit_mb", "positive");
  s.check_no_unknown_keys();
  // Checked now by the stage that owns them, not when a unit reaches its match step.
  try {
    stereo::check_options(m.sgm);
  } catch (const Error& e) {
    s.fail("", std::string("SGM options that sgm-match accepts (") + e.what() + ")");
  }
}

void parse_tiles(Section s, Config::Tiles& t) {
  s.get("size", t.size);
  require(t.size >= 64, s, "size", "at least 64 px");
  s.get("margin", t.margin);
  require(t.margin >= 0, s, "margin", ">= 0");
  s.check_no_unknown_keys();
}

void parse_triangulation(Section s, Config::Triangulation& t) {
  s.get("max_epipolar_error_px", t.max_epipolar_error_px);
  require(t.max_epipolar_error_px > 0, s, "max_epipolar_error_px", "positive");
  s.get("border_trim", t.border_trim);
  require(t.border_trim >= 0, s, "border_trim", ">= 0");
  std::optional<std::array<double, 2>> filter;
  fixed_array(s, "filter_3d", filter);
  if (filter) {
    t.filter_radius_m = (*filter)[0];
    t.filter_min_count = int((*filter)[1]);
    require(t.filter_radius_m > 0 && t.filter_min_count >= 1, s, "filter_3d",
            "[radius in metres, minimum count >= 1]");
  }
  s.check_no_unknown_keys();
}

void parse_dsm(Section s, Config::Dsm& d, const fs::path& base) {
  s.get("resolution", d.resolution);
  require(d.resolution > 0, s, "resolution", "positive (metres)");
  s.get("epsg", d.epsg);
  s.get("aggregation", d.aggregation);
  require_known_name(s, "aggregation", d.aggregation, dsm::parse_aggregation);
  s.get("fusion", d.fusion);
  require_known_name(s, "fusion", d.fusion, dsm::parse_fusion);
  fixed_array(s, "bounds", d.bounds);
  s.path("like", d.like, base);
  s.get("fill_holes", d.fill_holes);
  s.get("quicklook", d.quicklook);
  s.check_no_unknown_keys();
}

json optional_path(const fs::path& p) {
  return p.empty() ? json(nullptr) : json(p.string());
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
  fixed_array(top, "altitude_range", c.altitude_range);
  if (c.altitude_range && !((*c.altitude_range)[0] < (*c.altitude_range)[1]))
    top.fail("altitude_range", "[min, max] with min < max");
  top.path("dem", c.dem, base);
  parse_rectification(top.child("rectification"), c.rectification, base);
  parse_matcher(top.child("matcher"), c.matcher, base);
  parse_tiles(top.child("tiles"), c.tiles);
  parse_triangulation(top.child("triangulation"), c.triangulation);
  parse_dsm(top.child("dsm"), c.dsm, base);
  top.path("output", c.output, base);
  if (!top.has("output")) c.output = (base / "out").lexically_normal();
  top.get("threads", c.threads);
  top.get("parallel_units", c.parallel_units);
  if (c.parallel_units < 1) top.fail("parallel_units", ">= 1");
  top.has("schema");  // the resolved config carries these two; they are accepted back
  top.has("comment");
  top.check_no_unknown_keys();
  if (c.triangulation.border_trim > c.tiles.margin)
    throw_input_error(source, ": /triangulation/border_trim (", c.triangulation.border_trim,
                      ") must not exceed /tiles/margin (", c.tiles.margin,
                      "), or tile borders would lose points");
  return c;
}

Config read_config(const fs::path& path) {
  const std::string text = io::read_file(path);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw_input_error(path.string(), ": not valid JSON: ", e.what());
  }
  return parse_config(doc, path.parent_path(), path.string());
}

json to_json(const Config& c) {
  json images = json::array();
  for (const ImageEntry& e : c.images)
    images.push_back({{"image", e.image.string()},
                      {"rpc", optional_path(e.rpc)},
                      {"date", e.date.empty() ? json(nullptr) : json(e.date)}});
  json roi = nullptr;
  if (c.roi) roi = {{"x", c.roi->x}, {"y", c.roi->y}, {"w", c.roi->w}, {"h", c.roi->h}};
  if (!c.roi_geojson.empty()) roi = {{"geojson", c.roi_geojson.string()}};
  json pairs = c.pairs;
  if (c.pairs == "list") {
    pairs = json::array();
    for (const auto& p : c.pair_list) pairs.push_back({p[0], p[1]});
  }
  const auto& r = c.rectification;
  const auto& m = c.matcher;
  const auto& t = c.triangulation;
  const auto& d = c.dsm;
  return {{"schema", "diastereo.config"},
          {"images", images},
          {"roi", roi},
          {"pairs", pairs},
          {"synchronic_days", c.synchronic_days},
          {"altitude_range", c.altitude_range ? json(*c.altitude_range) : json(nullptr)},
          {"dem", optional_path(c.dem)},
          {"rectification",
           {{"matcher", r.matcher},
            {"model", optional_path(r.model)},
            {"warp", r.warp},
            {"margin_px", r.margin_px},
            {"quantile", r.quantile},
            {"vertical_gate_px", r.vertical_gate_px},
            {"min_matches", r.min_matches},
            {"survey_max_pixels", r.survey_max_pixels},
            {"row_band_px", r.row_band_px}}},
          {"matcher",
           {{"method", m.method},
            {"paths", m.sgm.paths},
            {"mgm", m.sgm.mgm},
            {"census", {m.sgm.census.width, m.sgm.census.height}},
            {"p1", m.sgm.p1},
            {"p2", m.sgm.p2},
            {"model", optional_path(m.model)},
            {"device", m.device},
            {"precision", m.precision},
            {"memory_limit_mb", m.sgm.memory_limit_mb}}},
          {"tiles", {{"size", c.tiles.size}, {"margin", c.tiles.margin}}},
          {"triangulation",
           {{"max_epipolar_error_px", t.max_epipolar_error_px},
            {"border_trim", t.border_trim},
            {"filter_3d", t.filter_radius_m > 0 ? json({t.filter_radius_m, t.filter_min_count})
                                                : json(nullptr)}}},
          {"dsm",
           {{"resolution", d.resolution},
            {"epsg", d.epsg ? json(d.epsg) : json(nullptr)},
            {"aggregation", d.aggregation},
            {"fusion", d.fusion},
            {"bounds", d.bounds ? json(*d.bounds) : json(nullptr)},
            {"like", optional_path(d.like)},
            {"fill_holes", d.fill_holes},
            {"quicklook", d.quicklook}}},
          {"output", c.output.string()},
          {"threads", c.threads},
          {"parallel_units", c.parallel_units}};
}

}  // namespace diastereo::pipeline
