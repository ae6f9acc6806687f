#pragma once
// A synthetic dataset: one scene seen by several dated views, written as the files the
// pipeline reads (uint16 GeoTIFFs with RPC tags, GT DSM and classes, exact xyz rasters) with
// a scene.json that records every parameter, the seed and the RPC fit residuals.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/synth/camera.hpp"
#include "diastereo/synth/render.hpp"
#include "diastereo/synth/scene.hpp"

namespace diastereo::synth {

struct ViewSpec {
  std::string name = "view";
  std::string datetime_utc = "2015-06-15T16:00:00Z";
  double incidence_deg = 15;
  double azimuth_deg = 270;  // from the scene towards the satellite, clockwise from north
  double track_azimuth_deg = 190;
  std::optional<double> sun_elevation_deg;  // computed from date, time and place unless given
  std::optional<double> sun_azimuth_deg;
  std::optional<std::string> season;  // summer, autumn, leaf-off, snow; default from the month
  bool wet_ground = false;
  std::optional<std::uint64_t> cars_seed;  // default: from the acquisition day
  bool building_absent = false;            // the changeable building does not exist yet
  int width = 512, height = 512;
  double gsd_m = 0.5;
  double gain = 1.0, offset_dn = 30.0, haze = 0.05, noise_dn = 4.0;
  int supersampling = 3;
  bool rgb = false;
  // Pointing error written into the RPC (the image keeps the exact camera): a shift in pixels
  // and a rotation about the image centre in degrees.
  double rpc_bias_x_px = 0, rpc_bias_y_px = 0, rpc_rotation_deg = 0;
  // A further shift of `rpc_bias_epipolar_px` along the view's epipolar direction against view
  // `rpc_bias_epipolar_view` (0-based; −1: none): the way this view sees a point move as it rises
  // along the other view's line of sight at the scene centre, i.e. a height error of that pair
  // (positive: the pair's heights come out higher). Added to rpc_bias_x/y_px when written.
  double rpc_bias_epipolar_px = 0;
  int rpc_bias_epipolar_view = -1;
  // Last, so that positional initialisers of the fields above still hold. Clouds over this view
  // only (synth/clouds.hpp): blobs and their shadows drawn into the image, their outlines written
  // as <name>.clouds.geojson.
  int clouds = 0;
};

struct DatasetSpec {
  std::string preset = "custom";
  SceneSpec scene;
  std::vector<ViewSpec> views;
};

// Presets: "synchronic", "diachronic", "multidate" (`views` dates over a year), "hard".
DatasetSpec preset_spec(const std::string& name, int multidate_views = 6);
std::vector<std::string> preset_names();

// JSON ↔ spec. Unknown keys, wrong types and impossible values are Error(Usage) naming the key.
nlohmann::json to_json(const DatasetSpec& spec);
// Applies the keys of `overrides` ({"scene": {...}, "views": [...]}) on top of `base`; "views"
// replaces the list, each view starting from the defaults of ViewSpec.
DatasetSpec apply_overrides(DatasetSpec base, const nlohmann::json& overrides,
                            const std::string& source);

struct WriteSpec {
  std::filesystem::path out_dir;
  bool write_xyz = false;
  bool quicklook = false;
  std::string layout = "plain";  // or "dfc": <AOI>_DSM.tif, <AOI>_DSM.txt, <AOI>_CLS.tif
  std::string aoi = "SYN_001";
  io::OutputFormat raster_format;  // --of / --co of every raster written
};

// The exact camera of a view of the scene (aimed at the scene centre at ground height).
PushbroomCamera view_camera(const Scene& scene, const ViewSpec& view);
// The unit image direction in which `view` sees the scene centre move as it rises along the
// line of sight of `against` (the pair's epipolar direction there, towards higher ground).
Point2 epipolar_direction(const Scene& scene, const ViewSpec& view, const ViewSpec& against);

// Generates and writes everything; returns the scene.json document (also written).
nlohmann::json write_dataset(const DatasetSpec& spec, const WriteSpec& out,
                             const io::Provenance& provenance, const Execution& execution);

}  // namespace diastereo::synth
