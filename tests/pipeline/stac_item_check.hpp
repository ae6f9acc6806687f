#pragma once
// What the STAC 1.0.0 Item JSON schema (item-spec/json-schema/item.json, with the GeoJSON
// Feature and the common metadata it includes) and the projection v1.1.0 and processing v1.1.0
// extension schemas require of an Item, written out as checks: no npm or Debian package ships
// those schemas for offline use, and the validators fetch them at run time. Each check is one
// requirement of those schemas; the result lists the ones an item breaks (empty: valid).

#include <algorithm>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace diastereo::test {
namespace stac_detail {

using nlohmann::json;

constexpr const char* kProjection =
    "https://stac-extensions.github.io/projection/v1.1.0/schema.json";
constexpr const char* kProcessing =
    "https://stac-extensions.github.io/processing/v1.1.0/schema.json";

struct Checker {
  std::vector<std::string> violations;
  void require(bool ok, const std::string& what) {
    if (!ok) violations.push_back(what);
  }
};

inline bool number_array(const json& v, std::size_t min, std::size_t max) {
  return v.is_array() && v.size() >= min && v.size() <= max &&
         std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); });
}

// RFC 3339 date-time as JSON schema's "date-time" format, in UTC as the item schema's
// datetime pattern (Z or +00:00) requires.
inline bool utc_date_time(const json& v) {
  static const std::regex pattern(
      R"(^\d{4}-\d{2}-\d{2}[Tt]\d{2}:\d{2}:\d{2}(\.\d+)?([Zz]|\+00:00)$)");
  return v.is_string() && std::regex_match(v.get<std::string>(), pattern);
}

inline void check_polygon(Checker& c, const json& g) {
  c.require(g.is_object() && g.value("type", "") == "Polygon", "geometry: a GeoJSON Polygon");
  if (!g.is_object() || !g.contains("coordinates")) return;
  const json& rings = g["coordinates"];
  c.require(rings.is_array() && !rings.empty(), "geometry.coordinates: an array of rings");
  for (const json& ring : rings) {
    c.require(ring.is_array() && ring.size() >= 4, "a linear ring has 4 positions or more");
    if (!ring.is_array() || ring.empty()) continue;
    for (const json& p : ring) c.require(number_array(p, 2, 3), "a position: 2 or 3 numbers");
    c.require(ring.front() == ring.back(), "a linear ring is closed");
  }
}

inline void check_bbox(Checker& c, const json& item) {
  const json& b = item.value("bbox", json());
  c.require(number_array(b, 4, 4) || number_array(b, 6, 6), "bbox: 4 or 6 numbers");
  if (!number_array(b, 4, 4) || !item["geometry"].is_object()) return;
  c.require(b[0] <= b[2] && b[1] <= b[3], "bbox: west <= east, south <= north");
  const json rings = item["geometry"].value("coordinates", json::array());
  if (rings.empty()) return;
  for (const json& p : rings.at(0))
    c.require(p[0] >= b[0] && p[0] <= b[2] && p[1] >= b[1] && p[1] <= b[3],
              "bbox: holds the geometry");
}

inline void check_datetime(Checker& c, const json& p) {
  c.require(p.contains("datetime"), "properties.datetime: required");
  const json& d = p.value("datetime", json());
  c.require(d.is_null() || utc_date_time(d), "properties.datetime: RFC 3339 in UTC, or null");
  if (d.is_null())
    c.require(p.contains("start_datetime") && p.contains("end_datetime"),
              "datetime null: start_datetime and end_datetime required");
  for (const char* key : {"start_datetime", "end_datetime", "created", "updated"})
    if (p.contains(key)) c.require(utc_date_time(p[key]), std::string(key) + ": RFC 3339 in UTC");
  if (p.contains("start_datetime") != p.contains("end_datetime"))
    c.violations.push_back("start_datetime and end_datetime go together");
}

inline void check_links_and_assets(Checker& c, const json& item) {
  c.require(item.value("links", json()).is_array(), "links: required, an array");
  for (const json& l : item.value("links", json::array()))
    c.require(l.is_object() && l.value("href", json()).is_string() &&
                  !l["href"].get<std::string>().empty() && l.value("rel", json()).is_string(),
              "a link: href and rel strings");
  c.require(item.value("assets", json()).is_object(), "assets: required, an object");
  const json assets = item.value("assets", json::object());
  for (const auto& [key, a] : assets.items()) {
    c.require(a.is_object() && a.value("href", json()).is_string() &&
                  !a["href"].get<std::string>().empty(),
              "asset " + key + ": an href string");
    if (!a.is_object()) continue;
    for (const char* text : {"title", "description", "type"})
      if (a.contains(text))
        c.require(a[text].is_string(), "asset " + key + "." + text + ": a string");
    if (a.contains("roles"))
      c.require(a["roles"].is_array() && std::all_of(a["roles"].begin(), a["roles"].end(),
                                                     [](const json& r) { return r.is_string(); }),
                "asset " + key + ".roles: an array of strings");
  }
}

inline bool has_prefix(const json& p, const std::string& prefix) {
  return std::any_of(p.items().begin(), p.items().end(),
                     [&](const auto& kv) { return kv.key().rfind(prefix, 0) == 0; });
}

inline void check_projection(Checker& c, const json& p) {
  if (p.contains("proj:epsg"))
    c.require(p["proj:epsg"].is_null() || p["proj:epsg"].is_number_integer(),
              "proj:epsg: an integer or null");
  if (p.contains("proj:shape"))
    c.require(p["proj:shape"].is_array() && p["proj:shape"].size() == 2 &&
                  p["proj:shape"][0].is_number_integer() && p["proj:shape"][1].is_number_integer(),
              "proj:shape: 2 integers");
  if (p.contains("proj:transform"))
    c.require(number_array(p["proj:transform"], 6, 6) || number_array(p["proj:transform"], 9, 9),
              "proj:transform: 6 or 9 numbers");
  if (p.contains("proj:bbox"))
    c.require(number_array(p["proj:bbox"], 4, 4) || number_array(p["proj:bbox"], 6, 6),
              "proj:bbox: 4 or 6 numbers");
  // The extension schema's anyOf: some proj: field where it is declared.
  c.require(has_prefix(p, "proj:"), "projection extension declared: a proj: field required");
}

inline void check_processing(Checker& c, const json& p) {
  if (p.contains("processing:software")) {
    const json& s = p["processing:software"];
    c.require(s.is_object() && !s.empty() &&
                  std::all_of(s.begin(), s.end(), [](const json& v) { return v.is_string(); }),
              "processing:software: an object of version strings");
  }
  for (const char* key : {"processing:lineage", "processing:level", "processing:facility"})
    if (p.contains(key)) c.require(p[key].is_string(), std::string(key) + ": a string");
  c.require(has_prefix(p, "processing:"),
            "processing extension declared: a processing: field required");
}

}  // namespace stac_detail

// The requirements the item breaks, one sentence each; empty when it meets them all.
inline std::vector<std::string> stac_item_violations(const nlohmann::json& item) {
  using namespace stac_detail;
  Checker c;
  if (!item.is_object()) return {"an item is a JSON object"};
  c.require(item.value("type", json()) == "Feature", "type: \"Feature\"");
  c.require(item.value("stac_version", json()) == "1.0.0", "stac_version: \"1.0.0\"");
  c.require(item.value("id", json()).is_string() && !item["id"].get<std::string>().empty(),
            "id: a non-empty string");
  const json exts = item.value("stac_extensions", json::array());
  c.require(exts.is_array() &&
                std::all_of(exts.begin(), exts.end(), [](const json& e) { return e.is_string(); }),
            "stac_extensions: an array of URI strings");
  c.require(std::set<json>(exts.begin(), exts.end()).size() == exts.size(),
            "stac_extensions: unique");
  c.require(item.contains("geometry"), "geometry: required");
  if (!item.value("geometry", json()).is_null()) {
    check_polygon(c, item["geometry"]);
    c.require(item.contains("bbox"), "bbox: required with a geometry");
    check_bbox(c, item);
  }
  const json p = item.value("properties", json());
  c.require(p.is_object(), "properties: required, an object");
  if (p.is_object()) {
    check_datetime(c, p);
    const auto declared = [&](const char* url) {
      return std::find(exts.begin(), exts.end(), url) != exts.end();
    };
    if (declared(kProjection)) check_projection(c, p);
    c.require(!has_prefix(p, "proj:") || declared(kProjection), "proj: fields: extension declared");
    if (declared(kProcessing)) check_processing(c, p);
    c.require(!has_prefix(p, "processing:") || declared(kProcessing),
              "processing: fields: extension declared");
  }
  check_links_and_assets(c, item);
  return c.violations;
}

}  // namespace diastereo::test
