#pragma once
// The pipeline configuration (docs/config.md): one JSON file, every key documented, unknown keys
// an error, relative paths resolved against the file's own folder. `resolve` fills in every
// default, so the resolved config written beside the outputs says exactly what ran.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/stereo/sgm.hpp"

namespace diastereo::pipeline {

struct ImageEntry {
  std::filesystem::path image;
  std::filesystem::path rpc;  // empty: the image's own RPC metadata
  std::string date;           // ISO 8601, optional (pair selection by date)
};

struct Roi {
  double x = 0, y = 0, w = 0, h = 0;  // in pixels of image 0 (the reference)
};

struct Config {
  std::string source;  // the config file (for messages); empty for in-memory configs
  std::vector<ImageEntry> images;
  std::optional<Roi> roi;             // none: the whole reference image
  std::filesystem::path roi_geojson;  // lon/lat polygon; converted to a reference-image ROI
  // "reference" (image 0 with each other), "all" (every i < j), "synchronic" / "diachronic"
  // (all pairs whose dates are at most / more than `synchronic_days` apart), or explicit pairs.
  std::string pairs = "reference";
  std::vector<std::array<int, 2>> pair_list;
  double synchronic_days = 30;
  std::optional<std::array<double, 2>> altitude_range;
  std::filesystem::path dem;

  struct Rectification {
    std::string matcher = "sift";  // sift, akaze, disk-lightglue
    std::filesystem::path model;
    std::string warp = "float";
    double margin_px = 50, quantile = 0.005, vertical_gate_px = 2;
    int min_matches = 20;
    double survey_max_pixels = 1e6;  // the pair survey matches an overview of at most this
    double row_band_px = 20;         // the classical matcher's ± row band on rectified canvases
  } rectification;

  struct Matcher {
    std::string method = "sgm";  // sgm or monster
    // sgm: the stage's own options and defaults; the config exposes paths, mgm, census, p1, p2
    // and memory_limit_mb, and checks them all (stereo::check_options) when it is loaded.
    stereo::SgmOptions sgm;
    // monster
    std::filesystem::path model;
    std::string device = "auto", precision = "fp32";
  } matcher;

  struct Tiles {
    int size = 512;   // target tile size in reference pixels (s2p's adjust_tile_size rule)
    int margin = 32;  // extra context rectified and matched around each tile
  } tiles;

  struct Triangulation {
    double max_epipolar_error_px = 1.0;
    int border_trim = 0;
    double filter_radius_m = 0;  // 0: no 3D filter
    int filter_min_count = 0;
  } triangulation;

  struct Dsm {
    double resolution = 0.5;
    int epsg = 0;  // 0: UTM of the scene
    std::string aggregation = "max";
    std::string fusion = "median";  // with several pairs: median of per-pair DSMs, or "none"
    std::optional<std::array<double, 4>> bounds;  // xmin ymin xmax ymax in the DSM CRS
    std::filesystem::path like;                   // a raster whose grid the DSM takes
    int fill_holes = 0;
    bool quicklook = true;
  } dsm;

  std::filesystem::path output = "out";
  int threads = 0;         // 0: all cores
  int parallel_units = 1;  // units run at the same time (threads are shared among them)
};

// Parses a config document; relative paths are resolved against `base_dir`. Error(Input) naming
// `source` and the key for unknown keys, wrong types or impossible values.
Config parse_config(const nlohmann::json& doc, const std::filesystem::path& base_dir,
                    const std::string& source);
Config read_config(const std::filesystem::path& path);

// Every key with its value (absolute paths): what docs/config.md documents, and what plans carry.
nlohmann::json to_json(const Config& config);

}  // namespace diastereo::pipeline
