// Vector masks: the polygons of every layer of a file OGR reads, brought once into the image's
// pixel coordinates (GDAL's corner convention) and filled row by row at each pixel's centre.

#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/gdal.hpp"
#include "internal.hpp"

namespace diastereo::mask::detail {
namespace {

namespace fs = std::filesystem;

using Ring = std::vector<Point2>;  // image pixel coordinates, corner convention
struct Polygon {
  std::vector<Ring> rings;  // the outer ring and its holes: filled even-odd
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
};

void add_ring(Polygon& polygon, const OGRLinearRing& ring, const std::string& where) {
  Ring r;
  for (int i = 0; i < ring.getNumPoints(); ++i) r.push_back({ring.getX(i), ring.getY(i)});
  if (r.size() < 3) throw_input_error(where, ": a polygon ring has fewer than 3 vertices");
  polygon.rings.push_back(std::move(r));
}

// Polygons of any nesting (multi, collections, curves made linear); points and lines are no area.
void collect(const OGRGeometry& g, std::vector<Polygon>& out, const std::string& where) {
  const OGRwkbGeometryType type = wkbFlatten(g.getGeometryType());
  if (type == wkbPolygon) {
    const OGRPolygon& p = *g.toPolygon();
    if (p.IsEmpty()) return;
    Polygon polygon;
    add_ring(polygon, *p.getExteriorRing(), where);
    for (int i = 0; i < p.getNumInteriorRings(); ++i)
      add_ring(polygon, *p.getInteriorRing(i), where);
    out.push_back(std::move(polygon));
  } else if (type == wkbMultiPolygon || type == wkbGeometryCollection) {
    for (const OGRGeometry* part : *g.toGeometryCollection()) collect(*part, out, where);
  } else if (type == wkbCurvePolygon || type == wkbMultiSurface) {
    const std::unique_ptr<OGRGeometry> linear(g.getLinearGeometry());
    collect(*linear, out, where);
  } else {
    throw_input_error(where, ": a ", OGRGeometryTypeToName(g.getGeometryType()),
                      " feature; masks are polygons (points and lines cover no area)");
  }
}

struct VectorLayer final : ImageMask::Layer {
  std::vector<Polygon> polygons;
  bool ground = false;
  std::string kind() const override { return ground ? "ground vector" : "vector"; }
  void burn(ImageU8& out, const Window& w) const override;
};

// Pixel (i, j) is inside when its centre (i + 0.5, j + 0.5) is (even-odd over the rings).
void fill(const Polygon& p, ImageU8& out, const Window& w) {
  const int j0 = std::max(w.y, static_cast<int>(std::floor(p.y0 - 0.5)));
  const int j1 = std::min(w.y + w.height - 1, static_cast<int>(std::ceil(p.y1 + 0.5)));
  std::vector<double> xs;
  for (int j = j0; j <= j1; ++j) {
    const double y = j + 0.5;
    xs.clear();
    for (const Ring& r : p.rings)
      for (std::size_t k = 0; k < r.size(); ++k) {
        const Point2 a = r[k], b = r[(k + 1) % r.size()];
        if ((a.y <= y) != (b.y <= y)) xs.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
      }
    std::sort(xs.begin(), xs.end());
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int i0 = std::max(w.x, static_cast<int>(std::ceil(xs[k] - 0.5)));
      const int i1 = std::min(w.x + w.width, static_cast<int>(std::ceil(xs[k + 1] - 0.5)));
      for (int i = i0; i < i1; ++i) out(i - w.x, j - w.y) = 1;
    }
  }
}

void VectorLayer::burn(ImageU8& out, const Window& w) const {
  for (const Polygon& p : polygons)
    if (p.x1 >= w.x && p.x0 <= w.x + w.width && p.y1 >= w.y && p.y0 <= w.y + w.height)
      fill(p, out, w);
}

io::GeoBox lonlat_box(const std::vector<Polygon>& polygons) {
  io::GeoBox box{1e300, 1e300, -1e300, -1e300};
  for (const Polygon& p : polygons)
    for (const Ring& r : p.rings)
      for (const Point2& v : r) {
        box.lon_min = std::min(box.lon_min, v.x), box.lon_max = std::max(box.lon_max, v.x);
        box.lat_min = std::min(box.lat_min, v.y), box.lat_max = std::max(box.lat_max, v.y);
      }
  return box;
}

void place_on_grid(std::vector<Polygon>& polygons, const std::string& crs, const MaskFile& mask,
                   const GridPlacement& grid) {
  const io::CrsTransform to_grid(crs, grid.crs);
  for (Polygon& p : polygons)
    for (Ring& r : p.rings)
      for (Point2& v : r) {
        if (!to_grid.forward(v.x, v.y))
          throw_input_error(mask.file.string(), ": a vertex (", v.x, ", ", v.y,
                            ") cannot be transformed to the grid's CRS");
        v = map_to_pixel(grid.geotransform, v.x, v.y);
      }
}

// Layer CRS → lon/lat → the image through its RPC at each vertex's height (or onto the grid).
void place_on_image(std::vector<Polygon>& polygons, const OGRSpatialReference& srs,
                    const MaskFile& mask, const Placement& placement) {
  const std::string where = mask.file.string();
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  const std::string crs = wkt ? wkt : "";
  CPLFree(wkt);
  if (placement.grid) return place_on_grid(polygons, crs, mask, *placement.grid);
  if (!placement.rpc)
    throw_input_error(where, ": a mask on the ground (its layer has a CRS) needs the image's RPC");
  const io::CrsTransform to_lonlat(crs, "EPSG:4326");
  for (Polygon& p : polygons)
    for (Ring& r : p.rings)
      for (Point2& v : r)
        if (!to_lonlat.forward(v.x, v.y))
          throw_input_error(where, ": a vertex (", v.x, ", ", v.y,
                            ") cannot be transformed to longitude/latitude");
  const GroundHeight height(mask, placement, lonlat_box(polygons));
  for (Polygon& p : polygons)
    for (Ring& r : p.rings)
      for (Point2& v : r) {
        const Point2 c = rpc::project(*placement.rpc, {v.x, v.y, height.at(v.x, v.y)});
        if (!std::isfinite(c.x) || !std::isfinite(c.y))
          throw_input_error(where, ": a vertex does not project into the image");
        v = {c.x + 0.5, c.y + 0.5};  // pixel centres are integers in the RPC's convention
      }
}

void bound(Polygon& p) {
  for (const Ring& r : p.rings)
    for (const Point2& v : r)
      p.x0 = std::min(p.x0, v.x), p.x1 = std::max(p.x1, v.x), p.y0 = std::min(p.y0, v.y),
      p.y1 = std::max(p.y1, v.y);
}

}  // namespace

Point2 map_to_pixel(const std::array<double, 6>& t, double e, double n) {
  const double det = t[1] * t[5] - t[2] * t[4];
  const double dx = e - t[0], dy = n - t[3];
  return {(t[5] * dx - t[2] * dy) / det, (-t[4] * dx + t[1] * dy) / det};
}

std::shared_ptr<const ImageMask::Layer> open_vector_mask(const MaskFile& mask,
                                                         std::array<int, 2> /*image_size*/,
                                                         const Placement& placement) {
  io::ensure_gdal_registered();
  const std::string where = mask.file.string();
  GDALDatasetUniquePtr ds(
      GDALDataset::Open(where.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr));
  if (!ds || ds->GetLayerCount() == 0) return nullptr;
  auto layer = std::make_shared<VectorLayer>();
  const OGRSpatialReference* srs = nullptr;
  for (OGRLayer* l : ds->GetLayers()) {
    std::vector<Polygon> polygons;
    for (const auto& feature : *l)
      if (const OGRGeometry* g = feature->GetGeometryRef()) collect(*g, polygons, where);
    if (polygons.empty()) continue;
    const OGRSpatialReference* layer_srs = l->GetSpatialRef();
    if (layer_srs) place_on_image(polygons, *layer_srs, mask, placement);
    if (!layer->polygons.empty() && bool(srs) != bool(layer_srs))
      throw_input_error(where, ": some layers have a CRS and some none; give one kind per file");
    srs = layer_srs;
    for (Polygon& p : polygons) bound(p), layer->polygons.push_back(std::move(p));
  }
  if (layer->polygons.empty())
    throw_input_error(where, ": no polygon in any layer; a mask needs at least one");
  layer->ground = srs != nullptr;
  return layer;
}

}  // namespace diastereo::mask::detail
