#pragma once
// rasterize-dsm as a library call (the executable and the pipeline driver both use it): point
// clouds (PLY or triangulate's "pointcloud" sidecars) → a float32 GeoTIFF DSM with CRS,
// geotransform and NaN nodata, an optional per-cell count raster and quicklook, and the "dsm"
// sidecar; data first, sidecar last (docs/architecture.md §4, §7).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/dsm/accumulate.hpp"
#include "diastereo/dsm/fuse.hpp"
#include "diastereo/dsm/grid.hpp"
#include "diastereo/io/dem.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/mask/mask.hpp"

namespace diastereo::dsm {

inline constexpr const char* kDsmKind = "dsm";

struct RasterizeJob {
  // The clouds, grouped by stereo pair. Without fusion every cloud goes into one DSM; with
  // median or average_if_close each group gives its own DSM on the common grid; they are
  // registered in height to group 0 and fused per cell (fuse.hpp).
  std::vector<std::vector<std::filesystem::path>> groups;
  // A reference DEM each group's DSM is anchored to before fusion: its offset to the DEM,
  // compared area for area (anchor.hpp), is removed; dsm.json's dem_anchor reports them.
  io::DemSource anchor_dem;
  std::filesystem::path output;     // dsm.tif; its sidecar is dsm.json
  std::filesystem::path count;      // optional uint32 raster: points per cell
  std::filesystem::path quicklook;  // optional PNG
  // With fusion (two groups or more): optional uint16 raster of the pairs with a height per
  // cell, and float32 raster of their spread (max − min after registration).
  std::filesystem::path pair_count, spread;
  // The grid: `like` (that raster's grid and CRS), else `bounds` (moved outward to multiples of
  // the resolution), else the union of the clouds' bounds (s2p's rule).
  double resolution = 0.5;
  std::optional<Bounds> bounds;
  std::filesystem::path like;
  int crs_epsg = 0;    // CRS of clouds whose PLY has no CRS comment (0: such clouds are refused)
  int t_srs_epsg = 0;  // output CRS (0: --like's, else the first cloud's)
  AccumulateOptions accumulate;
  FusionOptions fusion;
  int fill_holes = 0;  // fill NaN holes of at most this many cells (0: off)
  // Areas blanked after the fusion and the hole filling (mask/mask.hpp, docs/masks.md): vector
  // files in any CRS, rasters georeferenced or on the DSM's own grid.
  std::vector<mask::MaskFile> masks;
  // DSMs are COGs unless asked otherwise: the format GIS clients and web maps read directly.
  io::OutputFormat raster_format{"COG", {}};
  double memory_limit_mb = 8192;
  std::size_t chunk_points = std::size_t{1} << 20;
};

// Runs the job and returns the sidecar it wrote. Errors: Usage (options), Input (clouds, CRS,
// nothing inside the grid: no DSM is written then), Resource (memory budget).
nlohmann::json run_rasterize_dsm(const RasterizeJob& job, const io::Provenance& provenance,
                                 const Execution& execution = {});

}  // namespace diastereo::dsm
