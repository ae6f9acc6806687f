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

#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/dem.hpp"
#include "diastereo/io/options.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/rectify/rpc_rectify.hpp"
#include "diastereo/stereo/monster_infer.hpp"
#include "diastereo/stereo/sgm.hpp"
#include "diastereo/triangulate/triangulate.hpp"

namespace diastereo::pipeline {

struct ImageEntry {
  std::filesystem::path image;
  std::filesystem::path rpc;  // empty: the image's own RPC metadata
  std::string date;           // ISO 8601, optional (pair selection by date)
  // Clouds, water, anything to leave out (docs/masks.md): their pixels are no data for every
  // stage that reads the image, so they take no part in matching and give no points.
  std::vector<mask::MaskFile> masks;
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
  // A reference DEM (docs/design/absolute-heights.md): `dem` the file, `dem_vertical` its
  // datum when its CRS has none. It bounds the altitude range, checks every pair's heights
  // (survey.json dem_check) and, with `dem_anchoring`, anchors them: the bundle adjustment's
  // height gauge, or without it a vertical offset per pair at the merge. A pair still off the
  // DEM by more than the tolerance after that fails its units (exit 5).
  io::DemSource dem;
  bool dem_anchoring = true;
  double dem_sigma_m = 2;  // the DEM's height accuracy (1 σ): Copernicus GLO-30, SRTM-class
  std::optional<double> dem_tolerance_m;  // default: 3 · dem_sigma_m
  double dem_tolerance() const { return dem_tolerance_m.value_or(3 * dem_sigma_m); }
  // Make the RPCs agree before anything else (bundle/bundle_adjust.hpp): one image-space shift per
  // image from tie points over the ROI, no image held fixed; every stage then reads the corrected
  // RPCs. Default (unset): on for three images or more, and for two with a DEM to anchor them.
  std::optional<bool> bundle_adjust;
  // Set by the pipeline once the RPCs it names are the bundle adjustment's (written in the
  // resolved config and plan.json, read back): a DEM's anchoring is then in them, and the merge
  // adds no per-pair offset.
  bool bundle_adjusted = false;
  bool bundle_adjust_on() const {
    return bundle_adjust.value_or(images.size() >= 3 || (!dem.empty() && dem_anchoring));
  }

  // Each stage's section is read by that stage's option table (its options.hpp), into the options
  // or the job its runs start from: the stage owns the names, defaults and checks, the config none.
  // rectify::rectify_options(): matcher, model, warp, margins, gates, survey size, row band.
  rectify::RectifyJob rectification;

  struct Matcher {
    std::string method = "sgm";       // sgm or monster: the one choice the pipeline owns here
    stereo::SgmOptions sgm;           // stereo::sgm_options()
    stereo::MonsterInferJob monster;  // stereo::monster_options(): model, device, precision
  } matcher;

  struct Tiles {
    int size = 512;   // target tile size in reference pixels (s2p's adjust_tile_size rule)
    int margin = 32;  // extra context rectified and matched around each tile
  } tiles;

  // The job every tile's triangulation starts from: its options and isolated-point filter, read
  // through triangulate::triangulate_options().
  triangulate::TriangulateJob triangulation;

  // The file format of every unit's cloud (cloud.ply or cloud.las), which the merge reads back.
  struct PointCloud {
    io::CloudFormat format = io::CloudFormat::Ply;
  } point_cloud;

  struct Dsm {
    // dsm::rasterize_options(). Three defaults are the pipeline's own, measured: the points
    // of a cell are averaged (s2p's rule; bench/accuracy_sweep.sh: MAE 0.495 → 0.471 m over the
    // 18 sweep runs against rasterize-dsm's max, the paper's z-buffer, which the paper's
    // reproduction configs set); with several pairs the per-pair DSMs are fused by their
    // median (a single pair is never fused); and single-cell holes are filled, each by the mean
    // of its four neighbours (the sweep: completeness +1.2 to +8 points and MAE −0.002 to
    // −0.017 m per row; the paper's configs set 0, its protocol fills nothing).
    dsm::RasterizeJob raster = merge_defaults();
    bool quicklook = true;  // dsm.png beside dsm.tif (raster.masks: the "masks" key)

    static dsm::RasterizeJob merge_defaults() {
      dsm::RasterizeJob job;
      job.accumulate.aggregation = dsm::Aggregation::Mean;
      job.fusion.method = dsm::Fusion::Median;
      job.fill_holes = 1;
      return job;
    }
  } dsm;

  std::filesystem::path output = "out";
  int threads = 0;         // 0: all cores
  int parallel_units = 1;  // units run at the same time (threads are shared among them)
};

// The config's own top-level options (synchronic_days, the DEM's settings, bundle_adjust,
// threads, parallel_units) and the tiles section, declared once each (io/options.hpp); every
// stage's section has its stage's table.
const io::OptionTable<Config>& config_options();
const io::OptionTable<Config::Tiles>& tiles_options();
const io::OptionTable<Config::PointCloud>& point_cloud_options();

// Parses a config document; relative paths are resolved against `base_dir`. Error(Input) naming
// `source` and the key for unknown keys, wrong types or impossible values.
Config parse_config(const nlohmann::json& doc, const std::filesystem::path& base_dir,
                    const std::string& source);
Config read_config(const std::filesystem::path& path);

// Every key with its value (absolute paths): what docs/config.md documents, and what plans carry.
nlohmann::json to_json(const Config& config);

}  // namespace diastereo::pipeline
