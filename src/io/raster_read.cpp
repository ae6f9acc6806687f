// Opening, describing and reading rasters. Every read validates the request against the file
// before touching pixels, so a wrong band or window is reported in our words, not GDAL's.

#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <new>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "gdal_support.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;
using detail::DatasetHandle;
using detail::GdalErrorCapture;

const char* to_string(PixelType type) {
  switch (type) {
    case PixelType::UInt8: return "uint8";
    case PixelType::Int8: return "int8";
    case PixelType::UInt16: return "uint16";
    case PixelType::Int16: return "int16";
    case PixelType::UInt32: return "uint32";
    case PixelType::Int32: return "int32";
    case PixelType::UInt64: return "uint64";
    case PixelType::Int64: return "int64";
    case PixelType::Float32: return "float32";
    case PixelType::Float64: return "float64";
    case PixelType::Complex: return "complex";
    case PixelType::Unknown: break;
  }
  return "unknown";
}

namespace {

// VSIStat rather than std::filesystem so /vsizip/, /vsicurl/ ... paths work as GDAL sees them.
bool gdal_path_exists(const fs::path& path) {
  VSIStatBufL stat;
  return VSIStatExL(path.c_str(), &stat, VSI_STAT_EXISTS_FLAG) == 0;
}

DatasetHandle open_raster(const fs::path& path) {
  ensure_gdal_registered();
  if (!gdal_path_exists(path)) throw_input_error(path.string(), ": file not found");
  GdalErrorCapture errors;
  DatasetHandle dataset(GDALOpenEx(path.c_str(),
                                   GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR,
                                   nullptr, nullptr, nullptr));
  if (!dataset) throw_input_error(path.string(), ": not a raster GDAL can read", errors.suffix());
  if (GDALGetRasterCount(dataset.get()) == 0)
    throw_input_error(path.string(),
                      ": has no raster bands (a container of subdatasets? open one of them)");
  return dataset;
}

// GDAL 3.6 has no Int8 type: a signed byte band is a Byte band flagged in IMAGE_STRUCTURE.
bool is_signed_byte(GDALRasterBandH band) {
  if (GDALGetRasterDataType(band) != GDT_Byte) return false;
  const char* pixel_type = GDALGetMetadataItem(band, "PIXELTYPE", "IMAGE_STRUCTURE");
  return pixel_type && EQUAL(pixel_type, "SIGNEDBYTE");
}

PixelType band_pixel_type(GDALRasterBandH band) {
  if (is_signed_byte(band)) return PixelType::Int8;
  return detail::pixel_type_of(GDALGetRasterDataType(band));
}

std::optional<double> band_nodata(GDALRasterBandH band) {
  int has_nodata = FALSE;
  const double value = GDALGetRasterNoDataValue(band, &has_nodata);
  if (!has_nodata) return std::nullopt;
  return value;
}

std::optional<std::array<double, 6>> dataset_geotransform(GDALDatasetH dataset) {
  std::array<double, 6> geotransform{};
  if (GDALGetGeoTransform(dataset, geotransform.data()) != CE_None) return std::nullopt;
  return geotransform;
}

std::string crs_as_wkt2(OGRSpatialReferenceH srs) {
  char* wkt = nullptr;
  const char* const options[] = {"FORMAT=WKT2_2019", nullptr};
  std::string result;
  if (OSRExportToWktEx(srs, &wkt, options) == OGRERR_NONE && wkt) result = wkt;
  CPLFree(wkt);
  return result;
}

// The EPSG code the file names, or the one PROJ identifies for an equivalent definition.
std::optional<int> crs_epsg_code(OGRSpatialReferenceH srs) {
  OGRSpatialReferenceH copy = OSRClone(srs);
  const char* authority = OSRGetAuthorityName(copy, nullptr);
  if (!authority) OSRAutoIdentifyEPSG(copy);
  authority = OSRGetAuthorityName(copy, nullptr);
  const char* code = OSRGetAuthorityCode(copy, nullptr);
  std::optional<int> epsg;
  if (authority && code && EQUAL(authority, "EPSG")) epsg = std::atoi(code);
  OSRRelease(copy);
  return epsg;
}

std::map<std::string, std::string> metadata_domain(GDALDatasetH dataset,
                                                   const std::string& domain) {
  std::map<std::string, std::string> entries;
  CSLConstList items = GDALGetMetadata(dataset, domain.c_str());
  if (!items) return entries;
  if (domain.rfind("xml:", 0) == 0) {
    if (items[0]) entries[""] = items[0];
    return entries;
  }
  for (CSLConstList item = items; *item; ++item) {
    char* key = nullptr;
    const char* value = CPLParseNameValue(*item, &key);
    if (key) entries[key] = value ? value : "";
    CPLFree(key);
  }
  return entries;
}

std::vector<std::string> metadata_domain_names(GDALDatasetH dataset) {
  std::vector<std::string> names;
  char** list = GDALGetMetadataDomainList(dataset);
  for (char** name = list; name && *name; ++name) names.emplace_back(*name);
  CSLDestroy(list);
  return names;
}

std::string describe(const Window& w) {
  return cat("x=", w.x, " y=", w.y, " width=", w.width, " height=", w.height);
}

Window resolve_window(const fs::path& path, const std::optional<Window>& requested, int width,
                      int height) {
  if (!requested) return Window{0, 0, width, height};
  const Window& w = *requested;
  if (w.width <= 0 || w.height <= 0)
    throw_usage_error(path.string(), ": window ", describe(w),
                      " is empty: width and height must be positive");
  // 64-bit sums: x + width must not overflow for windows far outside the image.
  const bool inside = w.x >= 0 && w.y >= 0 && std::int64_t{w.x} + w.width <= width &&
                      std::int64_t{w.y} + w.height <= height;
  if (!inside)
    throw_input_error(path.string(), ": window ", describe(w), " is outside the image of size ",
                      width, "x", height);
  return w;
}

std::vector<int> resolve_bands(const fs::path& path, const std::vector<int>& requested,
                               int band_count) {
  if (requested.empty()) {
    std::vector<int> all(band_count);
    for (int i = 0; i < band_count; ++i) all[i] = i + 1;
    return all;
  }
  for (int band : requested)
    if (band < 1 || band > band_count)
      throw_input_error(path.string(), ": band ", band, " requested, the file has ", band_count,
                        band_count == 1 ? " band" : " bands", " (bands are numbered from 1)");
  return requested;
}

void reject_complex_bands(const fs::path& path, GDALDatasetH dataset,
                          const std::vector<int>& bands) {
  for (int band : bands) {
    const PixelType type = band_pixel_type(GDALGetRasterBand(dataset, band));
    if (type == PixelType::Complex || type == PixelType::Unknown)
      throw_input_error(
          path.string(), ": band ", band, " has pixel type ",
          GDALGetDataTypeName(GDALGetRasterDataType(GDALGetRasterBand(dataset, band))),
          ", expected an integer or real type");
  }
}

template <class T>
Image<T> allocate_image(const fs::path& path, const Window& window, std::size_t band_count) {
  try {
    return Image<T>(window.width, window.height, static_cast<int>(band_count));
  } catch (const std::bad_alloc&) {
    const double mib = double(window.width) * window.height * band_count * sizeof(T) / 1048576.0;
    throw_resource_error(path.string(), ": cannot allocate ", mib, " MiB to read window ",
                         describe(window), " of ", band_count, " bands; read smaller windows");
  }
}

// One band-sequential read of all the selected bands: GDAL converts to `type` as it reads.
void read_window(const fs::path& path, GDALDatasetH dataset, const Window& window,
                 std::vector<int> bands, GDALDataType type, void* buffer) {
  GdalErrorCapture errors;
  const CPLErr status = GDALDatasetRasterIO(
      dataset, GF_Read, window.x, window.y, window.width, window.height, buffer, window.width,
      window.height, type, static_cast<int>(bands.size()), bands.data(), 0, 0, 0);
  if (status != CE_None)
    throw_input_error(path.string(), ": cannot read window ", describe(window), errors.suffix());
}

void read_band_window(const fs::path& path, GDALRasterBandH band, const Window& window,
                      GDALDataType type, void* buffer) {
  GdalErrorCapture errors;
  const CPLErr status = GDALRasterIO(band, GF_Read, window.x, window.y, window.width, window.height,
                                     buffer, window.width, window.height, type, 0, 0);
  if (status != CE_None)
    throw_input_error(path.string(), ": cannot read window ", describe(window), errors.suffix());
}

// GDAL read the unsigned byte value; the file meant two's complement.
void reinterpret_as_signed_bytes(float* values, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i)
    if (values[i] > 127.0f) values[i] -= 256.0f;
}

// Types whose every value float32 holds exactly: the sentinel can be compared after conversion.
bool float_holds_every_value(PixelType type) {
  return type == PixelType::UInt8 || type == PixelType::Int8 || type == PixelType::UInt16 ||
         type == PixelType::Int16 || type == PixelType::Float32;
}

void replace_sentinel_with_nan(float* values, std::size_t count, float sentinel) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < count; ++i)
    if (values[i] == sentinel) values[i] = nan;
}

// For wide types (int32, float64, ...) two different stored values can round to the same
// float, so the sentinel is compared on a float64 copy of the band instead.
void replace_wide_sentinel_with_nan(const fs::path& path, GDALRasterBandH band,
                                    const Window& window, double sentinel, float* values) {
  std::vector<double> exact(static_cast<std::size_t>(window.width) * window.height);
  read_band_window(path, band, window, GDT_Float64, exact.data());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < exact.size(); ++i)
    if (exact[i] == sentinel) values[i] = nan;
}

void fix_band_values(const fs::path& path, GDALRasterBandH band, const Window& window,
                     float* values) {
  const std::size_t count = static_cast<std::size_t>(window.width) * window.height;
  const PixelType type = band_pixel_type(band);
  if (type == PixelType::Int8) reinterpret_as_signed_bytes(values, count);
  const std::optional<double> nodata = band_nodata(band);
  if (!nodata || std::isnan(*nodata)) return;  // NaN pixels are NaN already
  if (float_holds_every_value(type))
    replace_sentinel_with_nan(values, count, static_cast<float>(*nodata));
  else
    replace_wide_sentinel_with_nan(path, band, window, *nodata, values);
}

template <class T>
void require_lossless_conversion(const fs::path& path, GDALDatasetH dataset,
                                 const std::vector<int>& bands) {
  const GDALDataType target = detail::gdal_type_of<T>();
  for (int band_number : bands) {
    GDALRasterBandH band = GDALGetRasterBand(dataset, band_number);
    const GDALDataType stored = GDALGetRasterDataType(band);
    const bool lossless = !is_signed_byte(band) && GDALDataTypeUnion(stored, target) == target;
    if (!lossless)
      throw_input_error(path.string(), ": band ", band_number, " is ",
                        to_string(band_pixel_type(band)), ", which does not convert to ",
                        to_string(detail::pixel_type_of(target)),
                        " without loss; read it as float32 or as its own type");
  }
}

}  // namespace

std::optional<std::array<double, 2>> sampled_value_range(const fs::path& path, int band) {
  DatasetHandle dataset = open_raster(path);
  if (band < 1 || band > GDALGetRasterCount(dataset.get()))
    throw_usage_error(path.string(), ": no band ", band);
  GdalErrorCapture errors;  // a band without a valid pixel is an answer here, not an error
  double range[2] = {0, 0};
  if (GDALComputeRasterMinMax(GDALGetRasterBand(dataset.get(), band), TRUE, range) != CE_None ||
      !std::isfinite(range[0]) || !std::isfinite(range[1]))
    return std::nullopt;
  return std::array<double, 2>{range[0], range[1]};
}

RasterInfo raster_info(const fs::path& path, const std::vector<std::string>& metadata_domains) {
  DatasetHandle dataset = open_raster(path);
  GDALDatasetH ds = dataset.get();
  RasterInfo info;
  info.path = path;
  info.driver = GDALGetDriverShortName(GDALGetDatasetDriver(ds));
  info.width = GDALGetRasterXSize(ds);
  info.height = GDALGetRasterYSize(ds);
  for (int b = 1; b <= GDALGetRasterCount(ds); ++b) {
    GDALRasterBandH band = GDALGetRasterBand(ds, b);
    info.bands.push_back({band_pixel_type(band), band_nodata(band), GDALGetDescription(band)});
  }
  info.geotransform = dataset_geotransform(ds);
  if (OGRSpatialReferenceH srs = GDALGetSpatialRef(ds)) {
    info.crs_wkt = crs_as_wkt2(srs);
    info.epsg = crs_epsg_code(srs);
  }
  info.metadata_domains = metadata_domain_names(ds);
  for (const std::string& domain : metadata_domains)
    info.metadata[domain] = metadata_domain(ds, domain);
  return info;
}

Image<float> read_raster(const fs::path& path, const ReadOptions& options) {
  DatasetHandle dataset = open_raster(path);
  GDALDatasetH ds = dataset.get();
  const std::vector<int> bands = resolve_bands(path, options.bands, GDALGetRasterCount(ds));
  const Window window =
      resolve_window(path, options.window, GDALGetRasterXSize(ds), GDALGetRasterYSize(ds));
  reject_complex_bands(path, ds, bands);
  Image<float> image = allocate_image<float>(path, window, bands.size());
  read_window(path, ds, window, bands, GDT_Float32, image.data());
  for (std::size_t i = 0; i < bands.size(); ++i)
    fix_band_values(path, GDALGetRasterBand(ds, bands[i]), window,
                    image.band_data(static_cast<int>(i)));
  return image;
}

template <class T>
Image<T> read_raster_as(const fs::path& path, const ReadOptions& options) {
  DatasetHandle dataset = open_raster(path);
  GDALDatasetH ds = dataset.get();
  const std::vector<int> bands = resolve_bands(path, options.bands, GDALGetRasterCount(ds));
  const Window window =
      resolve_window(path, options.window, GDALGetRasterXSize(ds), GDALGetRasterYSize(ds));
  require_lossless_conversion<T>(path, ds, bands);
  Image<T> image = allocate_image<T>(path, window, bands.size());
  read_window(path, ds, window, bands, detail::gdal_type_of<T>(), image.data());
  return image;
}

#define DIASTEREO_IO_INSTANTIATE_READ(T) \
  template Image<T> read_raster_as<T>(const fs::path&, const ReadOptions&);
DIASTEREO_IO_RASTER_TYPES(DIASTEREO_IO_INSTANTIATE_READ)
#undef DIASTEREO_IO_INSTANTIATE_READ

}  // namespace diastereo::io
