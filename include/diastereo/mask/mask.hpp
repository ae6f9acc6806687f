#pragma once
// Masks: the pixels of an image that take no part in matching and give no points (clouds and
// their shadows, water, anything outside an area of interest). docs/masks.md says what a mask
// file may be, how it is placed, and why masked pixels become "no data".
//
// A mask file is a raster (non-zero = excluded) or a vector file OGR reads (polygons = excluded):
//  - a raster in the image's own pixel grid (same size, no CRS), or georeferenced (any CRS PROJ
//    knows, placed through the image's RPC at a height);
//  - a vector without a CRS in image pixel coordinates (x = column, y = row, pixel (i, j)
//    covering [i, i + 1) × [j, j + 1): GDAL's convention, DIMAP's MASKS/*.GML), or with one
//    (GeoJSON is lon/lat) on the ground, each vertex projected through the RPC at its height.
// Every mask is applied the same way: the excluded pixels become NaN as the image is read, so
// every stage that already honours no data (sparse matching, the warp, SGM, the network's
// masking, triangulation) honours masks without a test of its own.

#include <array>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/io/dem.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::mask {

struct MaskFile {
  std::filesystem::path file;
  // > 0 grows the excluded area by this many pixels (a cloud's soft edge, a polygon drawn
  // tight), < 0 shrinks it; in the image's pixels, whatever the file's own grid.
  int grow_px = 0;
  // Ground masks only: the ellipsoidal height (m) they are placed at. Default: the DEM under
  // each vertex or cell when one is given, else the middle of the altitude range.
  std::optional<double> height;
  friend bool operator==(const MaskFile&, const MaskFile&) = default;
};

// The command line's "FILE" or "FILE:GROW" (GROW a whole number of pixels, negative shrinks).
// Error(Usage) naming `flag` for an empty file name or a GROW that is not a whole number.
MaskFile parse_mask_argument(const std::string& text, const std::string& flag);
std::vector<MaskFile> parse_mask_arguments(const std::vector<std::string>& texts,
                                           const std::string& flag);

// A config's "FILE" or {"file": F, "grow_px": N, "height": H}, relative paths against
// `base_dir`; Error(Input) naming `where` and the key otherwise.
MaskFile mask_file_from_json(const nlohmann::json& value, const std::filesystem::path& base_dir,
                             const std::string& where);
nlohmann::json to_json(const MaskFile& mask);
nlohmann::json to_json(const std::vector<MaskFile>& masks);

// A georeferenced grid (a DSM's): ground masks are transformed into its CRS and cells.
struct GridPlacement {
  std::array<double, 6> geotransform{};  // GDAL order, pixel corners
  std::string crs;                       // anything PROJ reads (EPSG:32631, WKT)
};

// How ground masks reach the image: through its RPC (at a height), or onto a georeferenced grid.
struct Placement {
  std::optional<rpc::RpcModel> rpc;  // the image's; without it (or a grid) a ground mask is refused
  std::optional<GridPlacement> grid;  // instead of an RPC: a map grid
  double height = 0;                  // where no DEM (or no DEM cell) says otherwise
  io::DemSource dem;                  // optional
};

// The masks of one image, opened and placed once; cheap to copy (the layers are shared).
class ImageMask {
 public:
  ImageMask() = default;  // excludes nothing
  // Error(Input) naming the file: missing, neither a raster nor a vector file, a vector without
  // a polygon (points and lines cover no area), a raster of another size without a CRS, a CRS
  // PROJ cannot transform to lon/lat, a ground mask of an image without an RPC, or a vertex
  // that does not project.
  ImageMask(const std::vector<MaskFile>& files, std::array<int, 2> image_size,
            const Placement& placement);

  bool empty() const { return layers_.empty(); }
  const std::vector<MaskFile>& files() const { return files_; }
  // "a.geojson, b.tif": the files' names, for messages.
  std::string file_names() const;

  // 1 where a pixel of `window` (in the image's pixels) is excluded, 0 elsewhere.
  ImageU8 excluded(const Window& window) const;
  // Sets every band of the excluded pixels of `pixels` (the image's `window`) to NaN; returns
  // how many pixels it blanked.
  std::size_t blank(ImageF& pixels, const Window& window) const;
  // The same for file i alone, and what kind of mask it is (see describe).
  ImageU8 excluded_by(std::size_t i, const Window& window) const;
  std::string kind(std::size_t i) const;

  struct Layer;

 private:
  std::vector<MaskFile> files_;
  std::vector<std::shared_ptr<const Layer>> layers_;
};

// What run.json and the sidecars say about one image's masks: each file with its kind
// (raster, georeferenced raster, vector, ground vector), grow and the share of `region` it
// excludes (grown), and the total share.
nlohmann::json describe(const ImageMask& mask, const Window& region);

}  // namespace diastereo::mask
