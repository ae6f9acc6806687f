#include "diastereo/pipeline/images.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Box {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0;
  double x1 = -std::numeric_limits<double>::infinity(), y1 = x1;
  void add(const Point2& p) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
};

// The outer ring of the first polygon of a GeoJSON geometry, feature or feature collection.
std::vector<GeoPoint> polygon_vertices(const fs::path& path) {
  json doc;
  try {
    doc = json::parse(io::read_file(path));
  } catch (const json::exception& e) {
    throw_input_error(path.string(), ": not valid JSON: ", e.what());
  }
  if (doc.value("type", "") == "FeatureCollection" && doc.contains("features") &&
      !doc["features"].empty())
    doc = doc["features"][0];
  if (doc.value("type", "") == "Feature") doc = doc.value("geometry", json());
  const std::string type = doc.value("type", "");
  if ((type != "Polygon" && type != "MultiPolygon") || !doc.contains("coordinates"))
    throw_input_error(path.string(), ": expected a GeoJSON Polygon (or a feature holding one)");
  json ring = type == "Polygon" ? doc["coordinates"][0] : doc["coordinates"][0][0];
  std::vector<GeoPoint> points;
  for (const json& v : ring) {
    if (!v.is_array() || v.size() < 2 || !v[0].is_number() || !v[1].is_number())
      throw_input_error(path.string(), ": polygon vertices must be [lon, lat]");
    points.push_back({v[0].get<double>(), v[1].get<double>(), 0});
  }
  if (points.size() < 3)
    throw_input_error(path.string(), ": the polygon has fewer than 3 vertices");
  return points;
}

Tile clip_to_image(const Box& b, std::array<int, 2> size) {
  const int x0 = std::max(0, static_cast<int>(std::floor(b.x0)));
  const int y0 = std::max(0, static_cast<int>(std::floor(b.y0)));
  const int x1 = std::min(size[0], static_cast<int>(std::ceil(b.x1)) + 1);
  const int y1 = std::min(size[1], static_cast<int>(std::ceil(b.y1)) + 1);
  return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

}  // namespace

SceneImages::SceneImages(const Config& config) : config_(config) {
  for (const ImageEntry& e : config.images) {
    rpcs_.push_back(rpc::image_rpc(e.image, e.rpc));
    const io::RasterInfo info = io::raster_info(e.image);
    sizes_.push_back({info.width, info.height});
  }
}

std::array<double, 2> SceneImages::altitude_range(int image) const {
  if (config_.altitude_range) return *config_.altitude_range;
  return {rpcs_[image].min_altitude(), rpcs_[image].max_altitude()};
}

Tile SceneImages::reference_roi() const {
  if (config_.roi) {
    const Roi& r = *config_.roi;
    Box b;
    b.add({r.x, r.y});
    b.add({r.x + r.w - 1, r.y + r.h - 1});
    return clip_to_image(b, sizes_[0]);
  }
  if (config_.roi_geojson.empty()) return {0, 0, sizes_[0][0], sizes_[0][1]};
  const std::array<double, 2> range = altitude_range(0);
  const double h = config_.altitude_range ? 0.5 * (range[0] + range[1]) : rpcs_[0].alt_offset;
  Box b;
  for (GeoPoint g : polygon_vertices(config_.roi_geojson))
    b.add(rpc::project(rpcs_[0], {g.lon, g.lat, h}));
  return clip_to_image(b, sizes_[0]);
}

Tile SceneImages::roi_in(int image) const {
  const Tile ref = reference_roi();
  Tile t = ref;
  if (image != 0) {
    const std::array<double, 2> range = altitude_range(0);
    const double h = 0.5 * (range[0] + range[1]);
    Box b;
    for (const Point2& c :
         {Point2{double(ref.x), double(ref.y)}, Point2{double(ref.x + ref.w - 1), double(ref.y)},
          Point2{double(ref.x), double(ref.y + ref.h - 1)},
          Point2{double(ref.x + ref.w - 1), double(ref.y + ref.h - 1)}}) {
      const rpc::Localization g = rpc::localize(rpcs_[0], c, h);
      if (g.converged) b.add(rpc::project(rpcs_[image], {g.lon, g.lat, h}));
    }
    t = clip_to_image(b, sizes_[image]);
  }
  if (t.w <= 0 || t.h <= 0)
    throw_input_error(config_.source, ": the ROI does not overlap image ", image, " (",
                      config_.images[image].image.string(), ")");
  return t;
}

bool SceneImages::right_sees(int left, int right, const Tile& tile) const {
  Box b;
  for (double h : altitude_range(left))
    for (const Point2& c :
         {Point2{double(tile.x), double(tile.y)}, Point2{double(tile.x + tile.w), double(tile.y)},
          Point2{double(tile.x), double(tile.y + tile.h)},
          Point2{double(tile.x + tile.w), double(tile.y + tile.h)}}) {
      const rpc::Localization g = rpc::localize(rpcs_[left], c, h);
      if (g.converged) b.add(rpc::project(rpcs_[right], {g.lon, g.lat, h}));
    }
  const std::array<int, 2> size = sizes_[right];
  return b.x1 >= 0 && b.y1 >= 0 && b.x0 <= size[0] - 1 && b.y0 <= size[1] - 1;
}

}  // namespace diastereo::pipeline
