#pragma once
// The mask layers behind mask::ImageMask: one per file, each burning its excluded pixels into a
// window of the image's grid (before its grow; image_mask.cpp grows and combines them).

#include <array>
#include <filesystem>
#include <memory>
#include <string>

#include "diastereo/mask/mask.hpp"

namespace diastereo::mask {

struct ImageMask::Layer {
  virtual ~Layer() = default;
  // "raster", "georeferenced raster", "vector" (image coordinates) or "ground vector".
  virtual std::string kind() const = 0;
  // Sets `out(i, j)` to 1 where image pixel (window.x + i, window.y + j) is excluded; `out` is
  // window-sized and already zero where nothing else excluded it.
  virtual void burn(ImageU8& out, const Window& window) const = 0;
};

namespace detail {

// Map coordinates (e, n) → pixel coordinates (GDAL's corner convention) of a grid with
// geotransform `t` (rotated ones included).
Point2 map_to_pixel(const std::array<double, 6>& t, double e, double n);

// Each returns null when the file is not of its kind (a raster for the vector opener and so
// on), so that the caller can say "neither".
std::shared_ptr<const ImageMask::Layer> open_vector_mask(const MaskFile& mask,
                                                         std::array<int, 2> image_size,
                                                         const Placement& placement);
std::shared_ptr<const ImageMask::Layer> open_raster_mask(const MaskFile& mask,
                                                         std::array<int, 2> image_size,
                                                         const Placement& placement);

// The height a ground point (lon, lat) of `mask` is placed at: the mask's own, the DEM's, or
// the placement's default.
class GroundHeight {
 public:
  GroundHeight(const MaskFile& mask, const Placement& placement, const io::GeoBox& box);
  double at(double lon, double lat) const;

 private:
  std::optional<double> fixed_;
  double fallback_ = 0;
  std::optional<io::ReferenceDem> dem_;
};

}  // namespace detail
}  // namespace diastereo::mask
