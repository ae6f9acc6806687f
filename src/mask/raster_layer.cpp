// Raster masks: non-zero (finite) = excluded. In the image's own grid they are read window by
// window; georeferenced ones are sampled (nearest cell) where each image pixel's ground point
// falls, the pixels placed through the RPC at the mask's height on a coarse grid of nodes and
// interpolated between them (the RPC is smooth over a few pixels; localising every pixel is the
// cost of an iterative inversion per pixel).

#include <gdal_priv.h>

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/gdal.hpp"
#include "diastereo/io/raster.hpp"
#include "internal.hpp"

namespace diastereo::mask::detail {
namespace {

namespace fs = std::filesystem;

constexpr int kNodeStep = 8;  // image pixels between the nodes placed through the RPC

bool excluded_value(float v) {
  return std::isfinite(v) && v != 0;
}

struct GridRaster final : ImageMask::Layer {
  fs::path file;
  std::string kind() const override { return "raster"; }
  void burn(ImageU8& out, const Window& w) const override {
    const Window inside = intersect(w, Window{0, 0, size[0], size[1]});
    if (inside.empty()) return;
    const ImageF m = io::read_raster(file, {{1}, inside});
    for (int j = 0; j < inside.height; ++j)
      for (int i = 0; i < inside.width; ++i)
        if (excluded_value(m(i, j))) out(i + inside.x - w.x, j + inside.y - w.y) = 1;
  }
  std::array<int, 2> size{0, 0};
  static Window intersect(const Window& a, const Window& b) {
    const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
    const int x1 = std::min(a.x + a.width, b.x + b.width);
    const int y1 = std::min(a.y + a.height, b.y + b.height);
    return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
  }
};

struct GeoRaster final : ImageMask::Layer {
  fs::path file;
  MaskFile mask;
  Placement placement;
  io::RasterInfo info;
  std::shared_ptr<const io::CrsTransform> to_mask;  // lon/lat → the mask's CRS
  std::string kind() const override { return "georeferenced raster"; }
  void burn(ImageU8& out, const Window& w) const override;
  // The lon/lat box of the window's corners at the default height, a little grown (the DEM's
  // heights move them).
  io::GeoBox ground_box(const Window& w) const {
    io::GeoBox box{1e300, 1e300, -1e300, -1e300};
    const double h = mask.height.value_or(placement.height);
    for (const Point2 c :
         {Point2{double(w.x), double(w.y)}, Point2{double(w.x + w.width), double(w.y)},
          Point2{double(w.x), double(w.y + w.height)},
          Point2{double(w.x + w.width), double(w.y + w.height)}}) {
      const rpc::Localization g = rpc::localize(*placement.rpc, c, h);
      if (!g.converged) continue;
      box.lon_min = std::min(box.lon_min, g.lon), box.lon_max = std::max(box.lon_max, g.lon);
      box.lat_min = std::min(box.lat_min, g.lat), box.lat_max = std::max(box.lat_max, g.lat);
    }
    const double grow = 0.005;  // ~500 m
    return {box.lon_min - grow, box.lat_min - grow, box.lon_max + grow, box.lat_max + grow};
  }
  // Mask pixel coordinates (corner convention) of image pixel centre (x, y), NaN if none.
  Point2 node(double x, double y, const GroundHeight& height) const;
  Point2 mask_pixel(double e, double n) const;  // mask CRS → its pixel coordinates (corners)
};

Point2 GeoRaster::node(double x, double y, const GroundHeight& height) const {
  if (placement.grid) {  // the cell centre on the map, into the mask's CRS
    const std::array<double, 6>& g = placement.grid->geotransform;
    double e = g[0] + (x + 0.5) * g[1] + (y + 0.5) * g[2];
    double n = g[3] + (x + 0.5) * g[4] + (y + 0.5) * g[5];
    if (!to_mask->inverse(e, n)) return {NAN, NAN};
    return mask_pixel(e, n);
  }
  const double h0 = mask.height.value_or(placement.height);  // the DEM's is then read there
  rpc::Localization g = rpc::localize(*placement.rpc, {x, y}, h0);
  if (g.converged && !mask.height && !placement.dem.empty())
    g = rpc::localize(*placement.rpc, {x, y}, height.at(g.lon, g.lat));
  if (!g.converged) return {NAN, NAN};
  double e = g.lon, n = g.lat;
  if (!to_mask->inverse(e, n)) return {NAN, NAN};
  return mask_pixel(e, n);
}

Point2 GeoRaster::mask_pixel(double e, double n) const {
  return map_to_pixel(*info.geotransform, e, n);
}

void GeoRaster::burn(ImageU8& out, const Window& w) const {
  const int nx = w.width / kNodeStep + 2, ny = w.height / kNodeStep + 2;
  std::vector<Point2> nodes(static_cast<std::size_t>(nx) * ny);
  const GroundHeight height(mask, placement, placement.grid ? io::GeoBox{} : ground_box(w));
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int b = 0; b < ny; ++b)
    for (int a = 0; a < nx; ++a) {
      const Point2 p = node(w.x + a * kNodeStep, w.y + b * kNodeStep, height);
      nodes[b * nx + a] = p;
      if (std::isfinite(p.x))
        x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y),
        y1 = std::max(y1, p.y);
    }
  const int rx0 = std::max(0, static_cast<int>(std::floor(x0)));
  const int ry0 = std::max(0, static_cast<int>(std::floor(y0)));
  const int rx1 = std::min(info.width, static_cast<int>(std::ceil(x1)) + 1);
  const int ry1 = std::min(info.height, static_cast<int>(std::ceil(y1)) + 1);
  if (rx1 <= rx0 || ry1 <= ry0) return;  // the window's ground is off the mask
  const ImageF m = io::read_raster(file, {{1}, Window{rx0, ry0, rx1 - rx0, ry1 - ry0}});
  for (int j = 0; j < w.height; ++j)
    for (int i = 0; i < w.width; ++i) {
      const int a = i / kNodeStep, b = j / kNodeStep;
      const double fx = double(i % kNodeStep) / kNodeStep, fy = double(j % kNodeStep) / kNodeStep;
      const Point2 p00 = nodes[b * nx + a], p10 = nodes[b * nx + a + 1];
      const Point2 p01 = nodes[(b + 1) * nx + a], p11 = nodes[(b + 1) * nx + a + 1];
      const double px =
          (1 - fy) * ((1 - fx) * p00.x + fx * p10.x) + fy * ((1 - fx) * p01.x + fx * p11.x);
      const double py =
          (1 - fy) * ((1 - fx) * p00.y + fx * p10.y) + fy * ((1 - fx) * p01.y + fx * p11.y);
      if (!std::isfinite(px) || !std::isfinite(py)) continue;
      const int ci = static_cast<int>(std::floor(px)) - rx0,
                cj = static_cast<int>(std::floor(py)) - ry0;
      if (ci >= 0 && cj >= 0 && ci < m.width() && cj < m.height() && excluded_value(m(ci, cj)))
        out(i, j) = 1;
    }
}

// A pure pixel offset without a CRS is a crop of the image's grid (the CNES convention,
// rpc/read.hpp): the same grid as the image only when its size is the image's too.
bool in_image_grid(const io::RasterInfo& info) {
  return info.crs_wkt.empty();
}

}  // namespace

std::shared_ptr<const ImageMask::Layer> open_raster_mask(const MaskFile& mask,
                                                         std::array<int, 2> image_size,
                                                         const Placement& placement) {
  io::ensure_gdal_registered();
  const std::string where = mask.file.string();
  {
    GDALDatasetUniquePtr probe(
        GDALDataset::Open(where.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr));
    if (!probe || probe->GetRasterCount() == 0) return nullptr;
  }
  io::RasterInfo info = io::raster_info(mask.file);
  if (in_image_grid(info)) {
    if (info.width != image_size[0] || info.height != image_size[1])
      throw_input_error(where, ": a ", info.width, " x ", info.height,
                        " raster without a CRS is read in the image's pixel grid, but the image "
                        "is ",
                        image_size[0], " x ", image_size[1],
                        "; give a mask of the image's size, or georeference it");
    auto layer = std::make_shared<GridRaster>();
    layer->file = mask.file;
    layer->size = image_size;
    return layer;
  }
  if (!placement.rpc && !placement.grid)
    throw_input_error(where, ": a georeferenced mask needs the image's RPC to be placed");
  if (!info.geotransform)
    throw_input_error(where, ": a CRS but no geotransform; the mask cannot be placed");
  auto layer = std::make_shared<GeoRaster>();
  layer->file = mask.file;
  layer->mask = mask;
  layer->placement = placement;
  layer->to_mask = std::make_shared<io::CrsTransform>(
      info.crs_wkt, placement.grid ? placement.grid->crs : std::string("EPSG:4326"));
  layer->info = std::move(info);
  return layer;
}

}  // namespace diastereo::mask::detail
