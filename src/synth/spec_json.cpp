// Dataset specs as JSON: every key documented by to_json, unknown keys refused.

#include <set>

#include "diastereo/core/error.hpp"
#include "diastereo/synth/synth_scene.hpp"

namespace diastereo::synth {
namespace {

using nlohmann::json;

// Reads the keys of one JSON object into fields, then refuses any key it did not read.
class Fields {
 public:
  Fields(const json& object, std::string where) : object_(object), where_(std::move(where)) {
    if (!object_.is_object()) throw_usage_error(where_, ": expected a JSON object");
  }
  template <class T>
  void read(const char* key, T& field) {
    known_.insert(key);
    if (!object_.contains(key)) return;
    const json& v = object_.at(key);
    try {
      if constexpr (std::is_same_v<T, bool>) {
        if (!v.is_boolean()) throw std::invalid_argument("expected true or false");
      } else if constexpr (std::is_arithmetic_v<T>) {
        if (!v.is_number()) throw std::invalid_argument("expected a number");
        if constexpr (std::is_integral_v<T>)
          if (!v.is_number_integer() && !v.is_number_unsigned())
            throw std::invalid_argument("expected an integer");
      } else if constexpr (std::is_same_v<T, std::string>) {
        if (!v.is_string()) throw std::invalid_argument("expected a string");
      }
      field = v.get<T>();
    } catch (const std::exception& e) {
      throw_usage_error(where_, ": key '", key, "' has value ", v.dump(), ": ", e.what());
    }
  }
  template <class T>
  void read(const char* key, std::optional<T>& field) {
    if (object_.contains(key) && !object_.at(key).is_null()) {
      T value{};
      read(key, value);
      field = value;
    } else {
      known_.insert(key);
    }
  }
  // A key handled elsewhere: not an unknown key.
  void allow(const char* key) { known_.insert(key); }
  void finish() const {
    for (const auto& [key, value] : object_.items())
      if (!known_.count(key)) throw_usage_error(where_, ": unknown key '", key, "'");
  }

 private:
  const json& object_;
  std::string where_;
  std::set<std::string> known_;
};

template <class Visitor>
void visit_scene(SceneSpec& s, Visitor&& f) {
  f("center_lon", s.center_lon), f("center_lat", s.center_lat), f("epsg", s.epsg),
      f("size_m", s.size_m);
  f("gsd_m", s.gsd_m), f("ground_height_m", s.ground_height_m), f("relief_m", s.relief_m);
  f("block_m", s.block_m), f("road_width_m", s.road_width_m), f("building_fill", s.building_fill);
  f("tall_buildings", s.tall_buildings), f("max_height_m", s.max_height_m),
      f("tree_density", s.tree_density);
  f("water", s.water), f("car_occupancy", s.car_occupancy), f("seed", s.seed);
}

template <class Visitor>
void visit_view(ViewSpec& v, Visitor&& f) {
  f("name", v.name), f("datetime_utc", v.datetime_utc), f("incidence_deg", v.incidence_deg);
  f("azimuth_deg", v.azimuth_deg), f("track_azimuth_deg", v.track_azimuth_deg);
  f("sun_elevation_deg", v.sun_elevation_deg), f("sun_azimuth_deg", v.sun_azimuth_deg),
      f("season", v.season);
  f("wet_ground", v.wet_ground), f("cars_seed", v.cars_seed),
      f("building_absent", v.building_absent), f("clouds", v.clouds);
  f("width", v.width), f("height", v.height), f("gsd_m", v.gsd_m), f("gain", v.gain),
      f("offset_dn", v.offset_dn);
  f("haze", v.haze), f("noise_dn", v.noise_dn), f("supersampling", v.supersampling),
      f("rgb", v.rgb);
  f("rpc_bias_x_px", v.rpc_bias_x_px), f("rpc_bias_y_px", v.rpc_bias_y_px),
      f("rpc_rotation_deg", v.rpc_rotation_deg);
  f("rpc_bias_epipolar_px", v.rpc_bias_epipolar_px),
      f("rpc_bias_epipolar_view", v.rpc_bias_epipolar_view);
}

struct Writer {
  json& out;
  template <class T>
  void operator()(const char* key, const T& value) const {
    out[key] = value;
  }
  template <class T>
  void operator()(const char* key, const std::optional<T>& value) const {
    out[key] = value ? json(*value) : json(nullptr);
  }
};

}  // namespace

json to_json(const DatasetSpec& spec) {
  json scene = json::object(), views = json::array();
  SceneSpec s = spec.scene;
  visit_scene(s, Writer{scene});
  for (ViewSpec v : spec.views) {
    json view = json::object();
    visit_view(v, Writer{view});
    views.push_back(view);
  }
  return {{"preset", spec.preset}, {"scene", scene}, {"views", views}};
}

DatasetSpec apply_overrides(DatasetSpec base, const json& overrides, const std::string& source) {
  Fields top(overrides, source);
  std::string preset = base.preset;
  top.read("preset", preset);  // informative only: the preset itself is chosen on the command line
  if (overrides.contains("scene")) {
    Fields scene(overrides.at("scene"), source + ": scene");
    visit_scene(base.scene, [&](const char* key, auto& field) { scene.read(key, field); });
    scene.finish();
  }
  if (overrides.contains("views")) {
    const json& list = overrides.at("views");
    if (!list.is_array() || list.empty())
      throw_usage_error(source, ": views must be a non-empty array");
    base.views.clear();
    for (std::size_t i = 0; i < list.size(); ++i) {
      ViewSpec v;
      v.name = "view_" + std::to_string(i + 1);
      Fields view(list[i], source + ": views[" + std::to_string(i) + "]");
      visit_view(v, [&](const char* key, auto& field) { view.read(key, field); });
      view.finish();
      base.views.push_back(v);
    }
  }
  top.allow("scene");
  top.allow("views");
  top.finish();
  return base;
}

}  // namespace diastereo::synth
