// dsm.stac.json: the DSM as a STAC 1.0.0 Item (docs/report.md), with the projection (v1.1.0) and
// processing (v1.1.0) extensions, so that a catalogue (stac-browser, pystac, a STAC API) lists
// and opens it without reading our sidecars. Every href is relative: the folder can move.

#include <algorithm>
#include <optional>
#include <tuple>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/dates.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "report_sections.hpp"

namespace diastereo::pipeline::report_detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kProjection =
    "https://stac-extensions.github.io/projection/v1.1.0/schema.json";
constexpr const char* kProcessing =
    "https://stac-extensions.github.io/processing/v1.1.0/schema.json";
constexpr const char* kGeoTiff = "image/tiff; application=geotiff";

// A COG says so in its IMAGE_STRUCTURE metadata (GDAL's LAYOUT=COG, from the ghost header the
// COG driver writes); a tiled GeoTIFF without it is not announced as one.
std::string tiff_media_type(const fs::path& file) {
  const io::RasterInfo info = io::raster_info(file, {"IMAGE_STRUCTURE"});
  const auto domain = info.metadata.find("IMAGE_STRUCTURE");
  const bool cog = domain != info.metadata.end() && domain->second.count("LAYOUT") &&
                   domain->second.at("LAYOUT") == "COG";
  return cog ? std::string(kGeoTiff) + "; profile=cloud-optimized" : std::string(kGeoTiff);
}

struct AssetKind {
  const char* key;   // the asset's name in the item
  const char* file;  // its key in dsm.json's "files"
  const char* title;
  const char* role;
};

constexpr AssetKind kAssets[] = {
    {"dsm", "dsm", "DSM: heights above the WGS84 ellipsoid (m)", "data"},
    {"count", "count", "points per cell", "metadata"},
    {"pairs", "pair_count", "pairs with a height per cell", "metadata"},
    {"spread", "spread", "spread of the pairs' registered heights (m)", "metadata"},
    {"quicklook", "quicklook", "DSM quicklook", "overview"},
};

// Only the files that are there: an older run's missing products are not announced.
json assets(const RunFolder& f) {
  json out = json::object();
  const json files = f.dsm.value("files", json::object());
  for (const AssetKind& a : kAssets) {
    const json name = files.value(a.file, json());
    if (!name.is_string() || !fs::exists(f.dir / name.get<std::string>())) continue;
    const std::string file = name.get<std::string>();
    const std::string type = std::string(a.key) == "quicklook" ? std::string("image/png")
                                                               : tiff_media_type(f.dir / file);
    out[a.key] = {{"href", "./" + file},
                  {"type", type},
                  {"title", a.title},
                  {"roles", json::array({a.role})}};
  }
  return out;
}

std::string dsm_crs(const json& dsm) {
  const int epsg = dsm.value("epsg", 0);
  if (epsg > 0) return "EPSG:" + std::to_string(epsg);
  return dsm.value("grid", json::object()).value("crs_wkt", std::string());
}

// The grid's outline in longitude/latitude, counter-clockwise (RFC 7946 §3.1.6), closed.
json footprint(const json& dsm, const fs::path& sidecar) {
  const auto b = io::sidecar_field<std::array<double, 4>>(dsm, "/grid/bounds", sidecar);
  const io::CrsTransform to_wgs84(dsm_crs(dsm), "EPSG:4326");
  const std::array<std::array<double, 2>, 5> corners{
      {{b[0], b[1]}, {b[2], b[1]}, {b[2], b[3]}, {b[0], b[3]}, {b[0], b[1]}}};
  json ring = json::array();
  for (auto [x, y] : corners) {
    if (!to_wgs84.forward(x, y))
      throw_input_error(sidecar.string(), ": the DSM's corner (", x, ", ", y,
                        ") has no longitude/latitude");
    ring.push_back({x, y});
  }
  return {{"type", "Polygon"}, {"coordinates", json::array({ring})}};
}

json bbox_of(const json& polygon) {
  double x0 = 180, y0 = 90, x1 = -180, y1 = -90;
  for (const json& p : polygon["coordinates"][0]) {
    x0 = std::min(x0, p[0].get<double>()), x1 = std::max(x1, p[0].get<double>());
    y0 = std::min(y0, p[1].get<double>()), y1 = std::max(y1, p[1].get<double>());
  }
  return {x0, y0, x1, y1};
}

// The image's date: the config's "date", else the one the image file carries; none when neither.
std::optional<io::CalendarDate> image_date(const json& image) {
  try {
    const std::string given =
        image.value("date", json()).is_string() ? image["date"].get<std::string>() : "";
    if (!given.empty()) return io::parse_acquisition_date(given, "date");
    const auto found = io::acquisition_date_from_image(image.at("image").get<std::string>());
    if (found) return found->date;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

bool earlier(const io::CalendarDate& a, const io::CalendarDate& b) {
  return std::tie(a.year, a.month, a.day) < std::tie(b.year, b.month, b.day);
}

// STAC's time: the images' dates (a range over the days when they differ); the run's time when
// an image's date is unknown.
void set_datetime(json& properties, const RunFolder& f) {
  std::optional<io::CalendarDate> first, last;
  bool all_known = true;
  for (const json& image : f.config.value("images", json::array())) {
    const auto date = image_date(image);
    all_known = all_known && date.has_value();
    if (!date) continue;
    if (!first || earlier(*date, *first)) first = date;
    if (!last || earlier(*last, *date)) last = date;
  }
  if (!all_known || !first) {
    const json& doc = f.run.is_object() ? f.run : f.dsm;
    properties["datetime"] = doc.value("created_utc", std::string("1970-01-01T00:00:00Z"));
    return;
  }
  properties["datetime"] = nullptr;
  properties["start_datetime"] = io::to_iso(*first) + "T00:00:00Z";
  properties["end_datetime"] = io::to_iso(*last) + "T23:59:59Z";
}

// GDAL's geotransform (x0, dx, rx, y0, ry, dy) in STAC's order (dx, rx, x0, ry, dy, y0).
json stac_transform(const json& gt) {
  return {gt[1], gt[2], gt[0], gt[4], gt[5], gt[3]};
}

void set_projection(json& properties, const json& dsm, const fs::path& sidecar) {
  const int epsg = dsm.value("epsg", 0);
  properties["proj:epsg"] = epsg > 0 ? json(epsg) : json(nullptr);
  if (epsg <= 0) properties["proj:wkt2"] = dsm_crs(dsm);
  const auto size = io::sidecar_field<std::array<int, 2>>(dsm, "/grid/size", sidecar);
  properties["proj:shape"] = {size[1], size[0]};  // rows, columns
  properties["proj:transform"] =
      stac_transform(io::sidecar_field<json>(dsm, "/grid/geotransform", sidecar));
  properties["proj:bbox"] = io::sidecar_field<json>(dsm, "/grid/bounds", sidecar);
}

json inputs(const RunFolder& f) {
  json list = json::array();
  for (const json& image : f.config.value("images", json::array())) {
    json entry = {{"image", image.value("image", json())}};
    if (image.value("rpc", json()).is_string() && !image["rpc"].get<std::string>().empty())
      entry["rpc"] = image["rpc"];
    if (image.value("date", json()).is_string()) entry["date"] = image["date"];
    list.push_back(entry);
  }
  return list;
}

std::string lineage(const RunFolder& f) {
  int merged = 0;
  for (const ReportUnit& u : f.units)
    merged += u.status == TileStatus::Ok || u.status == TileStatus::Retried ||
              u.status == TileStatus::Reused;
  return cat("diastereo: ", f.pairs.size(), " stereo pair(s) of RPC images rectified, matched (",
             f.config.value("matcher", json::object()).value("method", std::string("?")),
             ") and triangulated in ", f.units.size(), " tiles, ", merged,
             " of them merged; pairs fused by ", f.dsm.value("fusion", std::string("?")));
}

json links(const RunFolder& f) {
  json out = json::array();
  if (fs::exists(f.dir / "run.json"))
    out.push_back({{"rel", "related"},
                   {"href", "./run.json"},
                   {"type", "application/json"},
                   {"title", "diastereo run log"}});
  if (fs::exists(f.dir / "report.html"))
    out.push_back({{"rel", "alternate"},
                   {"href", "./report.html"},
                   {"type", "text/html"},
                   {"title", "run report"}});
  return out;
}

}  // namespace

json stac_item(const RunFolder& f) {
  if (f.dsm.is_null()) return nullptr;
  const fs::path sidecar = f.dir / "dsm.json";
  const json geometry = footprint(f.dsm, sidecar);
  json properties = {
      {"title", "DSM of " + f.name},
      {"processing:software", {{"diastereo", f.dsm.value("tool_version", std::string("unknown"))}}},
      {"processing:lineage", lineage(f)},
      {"diastereo:inputs", inputs(f)}};
  if (f.dsm.value("created_utc", json()).is_string()) properties["created"] = f.dsm["created_utc"];
  set_datetime(properties, f);
  set_projection(properties, f.dsm, sidecar);
  return {{"type", "Feature"},
          {"stac_version", "1.0.0"},
          {"stac_extensions", {kProjection, kProcessing}},
          {"id", f.name + "-dsm"},
          {"geometry", geometry},
          {"bbox", bbox_of(geometry)},
          {"properties", properties},
          {"links", links(f)},
          {"assets", assets(f)}};
}

}  // namespace diastereo::pipeline::report_detail
