// A reference DEM read over a lon/lat box and brought to ellipsoidal heights
// (docs/design/absolute-heights.md §1).

#include "diastereo/io/dem.hpp"

#include <proj.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::io {
namespace {

namespace fs = std::filesystem;

// The geoid undulation N(lon, lat) (ellipsoidal height = orthometric height + N) from a PROJ
// vertical grid; one context per object, calls serialised (PJ objects are not thread-safe).
class GeoidGrid {
 public:
  GeoidGrid() = default;
  GeoidGrid(const GeoidGrid&) = delete;
  GeoidGrid& operator=(const GeoidGrid&) = delete;
  ~GeoidGrid() {
    if (pj_) proj_destroy(pj_);
    if (ctx_) proj_context_destroy(ctx_);
  }
  // True when PROJ opens `grid` (a name in PROJ's search path or a path).
  bool open(const std::string& grid) {
    ctx_ = proj_context_create();
    proj_log_level(ctx_, PJ_LOG_NONE);
    proj_context_set_enable_network(ctx_, 0);  // a DEM's datum never downloads anything
    const std::string pipeline =
        "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad "
        "+step +proj=vgridshift +grids=" +
        grid + " +multiplier=1 +step +proj=unitconvert +xy_in=rad +xy_out=deg";
    pj_ = proj_create(ctx_, pipeline.c_str());
    return pj_ != nullptr;
  }
  double undulation(double lon, double lat) const {
    std::lock_guard lock(mutex_);
    PJ_COORD c = proj_coord(lon, lat, 0, 0);
    c = proj_trans(pj_, PJ_FWD, c);
    return std::isfinite(c.xyz.z) && c.xyz.z != HUGE_VAL ? c.xyz.z
                                                         : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  PJ_CONTEXT* ctx_ = nullptr;
  PJ* pj_ = nullptr;
  mutable std::mutex mutex_;
};

// The grid files a datum name stands for: Debian's proj-data name first, then PROJ-data's.
std::vector<std::string> grids_of(const std::string& name) {
  if (name == "egm96") return {"egm96_15.gtx", "us_nga_egm96_15.tif"};
  if (name == "egm2008") return {"egm08_25.gtx", "us_nga_egm08_25.tif"};
  return {};
}

// What a DEM's own CRS says of its heights.
struct OwnDatum {
  std::string horizontal_wkt;  // the CRS without its vertical part
  std::string vertical;        // "" none, "ellipsoid" (a 3D geographic CRS), egm96, egm2008
  std::string vertical_name;   // the vertical CRS's name, for messages
};

OwnDatum own_datum(const std::string& wkt, const fs::path& file) {
  OwnDatum out{wkt, "", ""};
  PJ_CONTEXT* ctx = proj_context_create();
  proj_log_level(ctx, PJ_LOG_NONE);
  PJ* crs = proj_create(ctx, wkt.c_str());
  if (!crs) {
    proj_context_destroy(ctx);
    throw_input_error(file.string(), ": PROJ does not understand the DEM's CRS");
  }
  const PJ_TYPE type = proj_get_type(crs);
  if (type == PJ_TYPE_GEOGRAPHIC_3D_CRS) out.vertical = "ellipsoid";
  if (type == PJ_TYPE_COMPOUND_CRS) {
    PJ* horizontal = proj_crs_get_sub_crs(ctx, crs, 0);
    PJ* vertical = proj_crs_get_sub_crs(ctx, crs, 1);
    if (horizontal) out.horizontal_wkt = proj_as_wkt(ctx, horizontal, PJ_WKT2_2019, nullptr);
    if (vertical) {
      out.vertical_name = proj_get_name(vertical) ? proj_get_name(vertical) : "?";
      const char* auth = proj_get_id_auth_name(vertical, 0);
      const char* code = proj_get_id_code(vertical, 0);
      const std::string id = auth && code ? std::string(auth) + ":" + code : "";
      const std::string& name = out.vertical_name;
      if (id == "EPSG:5773" || name.find("EGM96") != std::string::npos) out.vertical = "egm96";
      if (id == "EPSG:3855" || name.find("EGM2008") != std::string::npos) out.vertical = "egm2008";
      if (out.vertical.empty()) out.vertical = "unsupported";
    }
    if (horizontal) proj_destroy(horizontal);
    if (vertical) proj_destroy(vertical);
  }
  proj_destroy(crs);
  proj_context_destroy(ctx);
  return out;
}

// The datum the heights are converted from: the DEM's own, else the one the user names, else
// the ellipsoid with a warning.
std::string resolve_vertical(const OwnDatum& own, const DemSource& source, std::string& warning) {
  const std::string& given = source.vertical;
  if (own.vertical == "unsupported" && given.empty())
    throw_input_error(source.file.string(), ": the DEM's vertical CRS \"", own.vertical_name,
                      "\" is not one diastereo converts (EGM96, EGM2008); give dem_vertical as "
                      "the PROJ geoid grid file of that datum");
  if (!own.vertical.empty() && own.vertical != "unsupported") {
    if (!given.empty() && given != own.vertical)
      throw_input_error(source.file.string(), ": the DEM's own vertical CRS is ", own.vertical,
                        " (\"", own.vertical_name, "\") but dem_vertical says \"", given,
                        "\"; drop dem_vertical or fix the file");
    return own.vertical;
  }
  if (!given.empty()) return given;
  warning = cat(source.file.string(),
                ": the DEM has no vertical CRS; its heights are taken as ellipsoidal (WGS84). Set "
                "dem_vertical (egm96 for SRTM and Copernicus GLO-30) if they are not");
  return "ellipsoid";
}

// The geoid grid of a datum (empty for the ellipsoid), its name in `label`.
std::shared_ptr<GeoidGrid> open_geoid(const std::string& vertical, const fs::path& file,
                                      std::string& label) {
  label = vertical;
  if (vertical == "ellipsoid") return nullptr;
  std::vector<std::string> candidates = grids_of(vertical);
  if (candidates.empty()) {  // a grid file
    if (!fs::is_regular_file(vertical))
      throw_input_error(file.string(), ": dem_vertical: the geoid grid file ", vertical,
                        " does not exist");
    candidates = {fs::absolute(vertical).string()};
  }
  for (const std::string& grid : candidates) {
    auto geoid = std::make_shared<GeoidGrid>();
    if (geoid->open(grid)) {
      label = vertical + " (" + fs::path(grid).filename().string() + ")";
      return geoid;
    }
  }
  std::string names;
  for (const std::string& g : candidates) names += (names.empty() ? "" : " or ") + g;
  throw_input_error(file.string(), ": the heights are on ", vertical, " but PROJ finds no grid ",
                    names, "; install it into PROJ's data folder (PROJ_DATA, ",
                    "/usr/share/proj) or give dem_vertical as the grid file's path");
}

// The DEM's cells (columns, rows: fractional, pixel centres at integers) that `box` covers.
struct CellBox {
  double c0 = 1e300, r0 = 1e300, c1 = -1e300, r1 = -1e300;
};

CellBox cells_of(const GeoBox& box, const CrsTransform* to_dem, const std::array<double, 6>& gt) {
  CellBox out;
  constexpr int kSteps = 8;  // the box's border sampled: a projected CRS bends its edges
  for (int i = 0; i <= kSteps; ++i)
    for (int j = 0; j <= kSteps; ++j) {
      if (i != 0 && i != kSteps && j != 0 && j != kSteps) continue;
      double x = box.lon_min + (box.lon_max - box.lon_min) * i / kSteps;
      double y = box.lat_min + (box.lat_max - box.lat_min) * j / kSteps;
      if (to_dem && !to_dem->forward(x, y)) continue;
      const double c = (x - gt[0]) / gt[1] - 0.5, r = (y - gt[3]) / gt[5] - 0.5;
      out.c0 = std::min(out.c0, c), out.c1 = std::max(out.c1, c);
      out.r0 = std::min(out.r0, r), out.r1 = std::max(out.r1, r);
    }
  return out;
}

}  // namespace

bool is_dem_datum_name(const std::string& v) {
  return v == "ellipsoid" || v == "egm96" || v == "egm2008";
}

void check_dem_vertical(const std::string& vertical, const std::string& key) {
  if (vertical.empty() || is_dem_datum_name(vertical) || fs::is_regular_file(vertical)) return;
  throw_input_error(key, ": expected ", kDemVerticalNames, ", got \"", vertical,
                    "\" (not a known datum, and no such file)");
}

std::string dem_datum_warning(const DemSource& source) {
  if (source.empty()) return "";
  const RasterInfo info = raster_info(source.file);
  if (info.crs_wkt.empty())
    throw_input_error(source.file.string(),
                      ": the DEM has no georeferencing (a geotransform and a CRS are needed)");
  std::string warning;
  resolve_vertical(own_datum(info.crs_wkt, source.file), source, warning);
  return warning;
}

ReferenceDem::ReferenceDem(const DemSource& source, const GeoBox& box) : file_(source.file) {
  const RasterInfo info = raster_info(file_);
  if (!info.geotransform || info.crs_wkt.empty())
    throw_input_error(file_.string(),
                      ": the DEM has no georeferencing (a geotransform and a CRS are needed)");
  const auto& gt = *info.geotransform;
  if (gt[2] != 0 || gt[4] != 0)
    throw_input_error(file_.string(), ": rotated DEM grids are not supported");
  const OwnDatum own = own_datum(info.crs_wkt, file_);
  const std::string vertical = resolve_vertical(own, source, warning_);
  const std::shared_ptr<GeoidGrid> geoid = open_geoid(vertical, file_, vertical_);
  try {
    to_dem_ = std::make_shared<CrsTransform>("EPSG:4326", own.horizontal_wkt);
  } catch (const Error&) {
    throw_input_error(file_.string(),
                      ": PROJ cannot transform longitude/latitude to the DEM's CRS");
  }
  const CellBox cells = cells_of(box, to_dem_.get(), gt);
  if (cells.c1 < cells.c0)
    throw_input_error(file_.string(), ": PROJ cannot place the region in the DEM's CRS");
  const int x0 = std::max(0, static_cast<int>(std::floor(cells.c0)) - 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(cells.r0)) - 1);
  const int x1 = std::min(info.width, static_cast<int>(std::ceil(cells.c1)) + 2);
  const int y1 = std::min(info.height, static_cast<int>(std::ceil(cells.r1)) + 2);
  if (x1 <= x0 || y1 <= y0)
    throw_input_error(file_.string(), ": the DEM does not cover the region (lon ", box.lon_min,
                      " to ", box.lon_max, ", lat ", box.lat_min, " to ", box.lat_max, ")");
  ReadOptions read;
  read.bands = {1};
  read.window = Window{x0, y0, x1 - x0, y1 - y0};
  const ImageF raw = read_raster(file_, read);
  width_ = raw.width(), height_ = raw.height();
  geotransform_ = gt;
  geotransform_[0] = gt[0] + x0 * gt[1], geotransform_[3] = gt[3] + y0 * gt[5];
  heights_.assign(raw.values().begin(), raw.values().end());
  if (geoid) {
    // N varies over tens of kilometres: on a lattice of at most 17 × 17 nodes, bilinear between.
    const int nx = std::min(width_, 17), ny = std::min(height_, 17);
    std::vector<double> n(std::size_t(nx) * ny);
    auto node_col = [&](int i) { return nx > 1 ? double(i) * (width_ - 1) / (nx - 1) : 0.0; };
    auto node_row = [&](int j) { return ny > 1 ? double(j) * (height_ - 1) / (ny - 1) : 0.0; };
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double x = geotransform_[0] + (node_col(i) + 0.5) * gt[1];
        double y = geotransform_[3] + (node_row(j) + 0.5) * gt[5];
        if (!to_dem_->inverse(x, y))
          throw_input_error(file_.string(), ": PROJ cannot place a DEM cell in longitude/latitude");
        n[std::size_t(j) * nx + i] = geoid->undulation(x, y);
        if (!std::isfinite(n[std::size_t(j) * nx + i]))
          throw_input_error(file_.string(), ": the geoid grid of ", vertical_,
                            " does not cover the DEM at lon ", x, ", lat ", y);
      }
    for (int r = 0; r < height_; ++r)
      for (int c = 0; c < width_; ++c) {
        const double u = nx > 1 ? double(c) * (nx - 1) / std::max(1, width_ - 1) : 0;
        const double v = ny > 1 ? double(r) * (ny - 1) / std::max(1, height_ - 1) : 0;
        const int i = std::min(nx - 2 < 0 ? 0 : nx - 2, static_cast<int>(u));
        const int j = std::min(ny - 2 < 0 ? 0 : ny - 2, static_cast<int>(v));
        const double a = nx > 1 ? u - i : 0, b = ny > 1 ? v - j : 0;
        auto at = [&](int ii, int jj) {
          return n[std::size_t(std::min(jj, ny - 1)) * nx + std::min(ii, nx - 1)];
        };
        const double shift = (1 - a) * (1 - b) * at(i, j) + a * (1 - b) * at(i + 1, j) +
                             (1 - a) * b * at(i, j + 1) + a * b * at(i + 1, j + 1);
        float& h = heights_[std::size_t(r) * width_ + c];
        if (std::isfinite(h)) h = static_cast<float>(h + shift);
      }
  }
  double lo = 1e300, hi = -1e300;
  for (float h : heights_)
    if (std::isfinite(h)) lo = std::min<double>(lo, h), hi = std::max<double>(hi, h);
  if (hi < lo) throw_input_error(file_.string(), ": the DEM has no valid height over the region");
  range_ = {lo, hi};
  constexpr int kLattice = 32;
  int covered = 0;
  for (int j = 0; j < kLattice; ++j)
    for (int i = 0; i < kLattice; ++i)
      covered += height(box.lon_min + (box.lon_max - box.lon_min) * (i + 0.5) / kLattice,
                        box.lat_min + (box.lat_max - box.lat_min) * (j + 0.5) / kLattice)
                     .has_value();
  coverage_ = double(covered) / (kLattice * kLattice);
}

std::optional<ReferenceDem::Cell> ReferenceDem::cell(double lon, double lat) const {
  double x = lon, y = lat;
  if (!to_dem_->forward(x, y)) return std::nullopt;
  const double c = std::floor((x - geotransform_[0]) / geotransform_[1]);
  const double r = std::floor((y - geotransform_[3]) / geotransform_[5]);
  if (!(c >= 0 && r >= 0 && c < width_ && r < height_)) return std::nullopt;
  const std::size_t index = std::size_t(r) * width_ + std::size_t(c);
  return Cell{index, heights_[index]};
}

std::optional<double> ReferenceDem::height(double lon, double lat) const {
  double x = lon, y = lat;
  if (!to_dem_->forward(x, y)) return std::nullopt;
  const double c = (x - geotransform_[0]) / geotransform_[1] - 0.5;
  const double r = (y - geotransform_[3]) / geotransform_[5] - 0.5;
  if (!(c >= -0.5 && r >= -0.5 && c <= width_ - 0.5 && r <= height_ - 0.5)) return std::nullopt;
  const int i = std::clamp(static_cast<int>(std::floor(c)), 0, std::max(0, width_ - 2));
  const int j = std::clamp(static_cast<int>(std::floor(r)), 0, std::max(0, height_ - 2));
  const double a = std::clamp(c - i, 0.0, 1.0), b = std::clamp(r - j, 0.0, 1.0);
  double sum = 0, weight = 0;
  for (int dj = 0; dj <= 1; ++dj)
    for (int di = 0; di <= 1; ++di) {
      const int ii = std::min(i + di, width_ - 1), jj = std::min(j + dj, height_ - 1);
      const float h = heights_[std::size_t(jj) * width_ + ii];
      const double w = (di ? a : 1 - a) * (dj ? b : 1 - b);
      if (std::isfinite(h) && w > 0) sum += w * h, weight += w;
    }
  if (weight > 1e-9) return sum / weight;
  // The point sits on a nodata cell: the mean of its valid neighbours, if any.
  const int nc = static_cast<int>(std::lround(c)), nr = static_cast<int>(std::lround(r));
  int count = 0;
  for (int jj = std::max(0, nr - 1); jj <= std::min(height_ - 1, nr + 1); ++jj)
    for (int ii = std::max(0, nc - 1); ii <= std::min(width_ - 1, nc + 1); ++ii) {
      const float h = heights_[std::size_t(jj) * width_ + ii];
      if (std::isfinite(h)) sum += h, ++count;
    }
  if (!count) return std::nullopt;
  return sum / count;
}

}  // namespace diastereo::io
