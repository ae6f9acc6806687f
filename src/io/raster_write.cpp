// Atomic GeoTIFF / COG writing. Everything is validated before a file is created; the file is
// then written under its temporary name and renamed. GTiff is created directly (so GDAL keeps
// every metadata domain in the TIFF); COG can only be made by CreateCopy, from an in-memory
// view of the image that copies no pixels.

#include <cpl_string.h>
#include <gdal.h>
#include <gdal_alg.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <set>
#include <type_traits>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/raster.hpp"
#include "gdal_support.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;
using detail::DatasetHandle;
using detail::GdalErrorCapture;

namespace {

// Side files GDAL keeps beside a raster; a stale one next to a replaced file would be read as
// part of the new file (PAM metadata, external overviews, masks).
const char* const kSideFileSuffixes[] = {".aux.xml", ".ovr", ".msk"};

// An AtomicFile that also accounts for the side files GDAL may create under the temporary name
// (e.g. "X.tif.tmp-123.aux.xml" for PAM metadata a TIFF profile cannot hold): they move with
// the raster on commit and are removed with it on failure, so no temporary name is left behind.
class RasterOutput {
 public:
  explicit RasterOutput(const fs::path& final_path) : file_(final_path) {}
  ~RasterOutput() {
    if (committed_) return;
    std::error_code ec;
    for (const fs::path& side : temp_side_files()) fs::remove(side, ec);
  }
  RasterOutput(const RasterOutput&) = delete;
  RasterOutput& operator=(const RasterOutput&) = delete;

  const fs::path& temp_path() const { return file_.temp_path(); }

  // Side files first, the raster last: the raster's final name is what marks completion.
  void commit() {
    remove_stale_side_files();
    for (const fs::path& side : temp_side_files()) move_side_file(side);
    file_.commit();
    committed_ = true;
  }

 private:
  std::vector<fs::path> temp_side_files() const {
    const std::string prefix = temp_path().filename().string();
    const fs::path folder = temp_path().has_parent_path() ? temp_path().parent_path() : ".";
    std::vector<fs::path> found;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string name = entry.path().filename().string();
      // "X.tmp-12.aux.xml" is ours; "X.tmp-123" (another process's temporary) is not.
      const bool ours = name.size() > prefix.size() &&
                        name.compare(0, prefix.size(), prefix) == 0 &&
                        (name[prefix.size()] == '.' || name[prefix.size()] == '_');
      if (ours) found.push_back(entry.path());
    }
    return found;
  }

  void remove_stale_side_files() const {
    std::error_code ec;
    for (const char* suffix : kSideFileSuffixes)
      fs::remove(fs::path(file_.final_path().string() + suffix), ec);
  }

  void move_side_file(const fs::path& side) const {
    const std::string suffix =
        side.filename().string().substr(temp_path().filename().string().size());
    const fs::path target = file_.final_path().string() + suffix;
    std::error_code ec;
    fs::rename(side, target, ec);
    if (ec)
      throw_runtime_error("cannot rename ", side.string(), " to ", target.string(), ": ",
                          ec.message());
  }

  AtomicFile file_;
  bool committed_ = false;
};

GDALDriverH output_driver(const fs::path& path, const std::string& format) {
  if (std::ranges::find(output_formats(), format) == output_formats().end())
    throw_usage_error(path.string(), ": output format \"", format,
                      "\" is not supported; expected \"GTiff\" or \"COG\"");
  GDALDriverH driver = GDALGetDriverByName(format.c_str());
  if (!driver) throw_runtime_error("this GDAL build has no ", format, " driver");
  return driver;
}

std::string upper(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return text;
}

bool is_false_word(const char* value) {
  return value &&
         (EQUAL(value, "NO") || EQUAL(value, "FALSE") || EQUAL(value, "OFF") || EQUAL(value, "0"));
}

// The TIFF predictor only applies to these codecs; GDAL warns and ignores it for others.
bool compression_takes_predictor(const char* compress) {
  return compress && (EQUAL(compress, "DEFLATE") || EQUAL(compress, "ZSTD") ||
                      EQUAL(compress, "LZW") || EQUAL(compress, "LZMA"));
}

CPLStringList default_creation_options(const std::string& format, bool is_real, int width,
                                       int height) {
  CPLStringList options;
  options.SetNameValue("COMPRESS", "DEFLATE");
  options.SetNameValue("BIGTIFF", "IF_SAFER");
  if (format == "COG") {
    options.SetNameValue("BLOCKSIZE", "256");
    options.SetNameValue("PREDICTOR", "YES");  // COG picks 2 or 3 from the data type
    // Heights, counts and images alike: the mean of the cells (NaN-aware), not GDAL's cubic
    // default, which rings at building edges.
    options.SetNameValue("RESAMPLING", "AVERAGE");
    return options;
  }
  options.SetNameValue("PREDICTOR", is_real ? "3" : "2");
  if (width >= 256 && height >= 256) {  // smaller images: strips waste no padding
    options.SetNameValue("TILED", "YES");
    options.SetNameValue("BLOCKXSIZE", "256");
    options.SetNameValue("BLOCKYSIZE", "256");
  }
  return options;
}

// Defaults first, the caller's options on top; then the defaults the caller's choices make
// meaningless are dropped (a predictor without a codec that takes one, block sizes of strips).
CPLStringList resolve_creation_options(const fs::path& path, const WriteOptions& options,
                                       bool is_real, int width, int height) {
  CPLStringList resolved = default_creation_options(options.format, is_real, width, height);
  std::set<std::string> user_keys;
  for (const std::string& option : options.creation_options) {
    if (!is_creation_option(option))
      throw_usage_error(path.string(), ": creation option \"", option, "\" is not KEY=VALUE");
    const std::size_t equals = option.find('=');
    const std::string key = upper(option.substr(0, equals));
    resolved.SetNameValue(key.c_str(), option.substr(equals + 1).c_str());
    user_keys.insert(key);
  }
  auto drop_default = [&](const char* key) {
    if (!user_keys.count(key)) resolved.SetNameValue(key, nullptr);
  };
  if (!compression_takes_predictor(resolved.FetchNameValue("COMPRESS"))) drop_default("PREDICTOR");
  if (is_false_word(resolved.FetchNameValue("TILED"))) {
    drop_default("BLOCKXSIZE");
    drop_default("BLOCKYSIZE");
  }
  return resolved;
}

// GDAL only warns about unknown options or values; a typo in --co should stop the run.
void validate_creation_options(const fs::path& path, GDALDriverH driver,
                               const CPLStringList& options) {
  GdalErrorCapture errors;
  if (!GDALValidateCreationOptions(driver, options.List()))
    throw_usage_error(path.string(), ": invalid creation option for the ",
                      GDALGetDriverShortName(driver), " driver", errors.suffix());
}

struct SrsRelease {
  void operator()(OGRSpatialReferenceH srs) const {
    if (srs) OSRRelease(srs);
  }
};
using SrsHandle = std::unique_ptr<std::remove_pointer_t<OGRSpatialReferenceH>, SrsRelease>;

// Everything the file will carry besides pixels, checked before any file is created so that a
// bad request is an Error(Usage) that leaves nothing behind.
struct RasterDescription {
  std::optional<std::array<double, 6>> geotransform;
  SrsHandle crs;
  std::optional<double> nodata;
  std::vector<std::string> band_descriptions;
  std::vector<std::pair<std::string, CPLStringList>> metadata;  // domain, entries
};

std::string abbreviated(const std::string& text, std::size_t length = 80) {
  return text.size() <= length ? text : text.substr(0, length) + "...";
}

SrsHandle parse_crs(const fs::path& path, const std::string& crs) {
  if (crs.empty()) return nullptr;
  SrsHandle srs(OSRNewSpatialReference(nullptr));
  GdalErrorCapture errors;
  if (OSRSetFromUserInput(srs.get(), crs.c_str()) != OGRERR_NONE)
    throw_usage_error(path.string(), ": CRS \"", abbreviated(crs),
                      "\" is not one GDAL understands (expected \"EPSG:<code>\", WKT or PROJ)",
                      errors.suffix());
  OSRSetAxisMappingStrategy(srs.get(), OAMS_TRADITIONAL_GIS_ORDER);
  return srs;
}

// NaN for real images unless told otherwise; integers only when asked, and only a value the
// pixel type can store (GDAL would otherwise declare a sentinel no pixel can ever equal).
template <class T>
std::optional<double> nodata_for(const fs::path& path, const WriteOptions& options) {
  if constexpr (std::is_floating_point_v<T>) {
    return options.nodata.value_or(std::numeric_limits<double>::quiet_NaN());
  } else {
    if (!options.nodata) return std::nullopt;
    const double value = *options.nodata;
    const bool representable = std::isfinite(value) && value == std::trunc(value) &&
                               value >= double(std::numeric_limits<T>::lowest()) &&
                               value <= double(std::numeric_limits<T>::max());
    if (!representable)
      throw_usage_error(path.string(), ": nodata ", value, " cannot be stored in ",
                        to_string(detail::pixel_type_of(detail::gdal_type_of<T>())), " pixels");
    return value;
  }
}

std::vector<std::string> checked_band_descriptions(const fs::path& path,
                                                   const std::vector<std::string>& descriptions,
                                                   int band_count) {
  if (!descriptions.empty() && static_cast<int>(descriptions.size()) != band_count)
    throw_usage_error(path.string(), ": ", descriptions.size(), " band descriptions given for ",
                      band_count, " bands");
  return descriptions;
}

// Domains GDAL fills itself from the file's structure; values set there would be dropped.
bool is_reserved_domain(const std::string& domain) {
  return domain == "IMAGE_STRUCTURE" || domain == "SUBDATASETS" || domain == "DERIVED_SUBDATASETS";
}

// GDAL silently omits the RPC tag when the set is incomplete; say so instead.
void require_complete_rpc(const fs::path& path, const CPLStringList& entries) {
  GdalErrorCapture errors;
  GDALRPCInfoV2 rpc;
  if (!GDALExtractRPCInfoV2(entries.List(), &rpc))
    throw_usage_error(path.string(),
                      ": metadata domain RPC is incomplete: it needs LINE_OFF, SAMP_OFF, LAT_OFF, "
                      "LONG_OFF, HEIGHT_OFF, the five *_SCALE values and 20 coefficients in each "
                      "of LINE_NUM_COEFF, LINE_DEN_COEFF, SAMP_NUM_COEFF, SAMP_DEN_COEFF",
                      errors.suffix());
}

// GDAL < 3.8 copies only the default and RPC domains in CreateCopy (COPY_SRC_MDD came in 3.8),
// and COG files can only be made by copying: refuse rather than drop the others silently.
void require_copyable_domain(const fs::path& path, const std::string& format,
                             const std::string& domain) {
#if GDAL_VERSION_NUM < GDAL_COMPUTE_VERSION(3, 8, 0)
  if (format == "COG" && !domain.empty() && domain != "RPC")
    throw_usage_error(path.string(), ": metadata domain \"", domain, "\" cannot be written to a ",
                      "COG with GDAL ", GDALVersionInfo("RELEASE_NAME"),
                      " (only the default and RPC domains); write GTiff or use the default domain");
#else
  (void)path, (void)format, (void)domain;
#endif
}

CPLStringList domain_entries(const fs::path& path, const std::string& domain,
                             const std::map<std::string, std::string>& entries) {
  CPLStringList list;
  if (domain.rfind("xml:", 0) == 0) {  // one XML document, not KEY=VALUE pairs
    if (auto document = entries.find(""); document != entries.end())
      list.AddString(document->second.c_str());
    return list;
  }
  for (const auto& [key, value] : entries) {
    if (key.empty() || key.find_first_of("= \t\n") != std::string::npos)
      throw_usage_error(path.string(), ": metadata key \"", key, "\" in domain \"", domain,
                        "\" must be non-empty, without '=' or white space");
    list.SetNameValue(key.c_str(), value.c_str());
  }
  return list;
}

std::vector<std::pair<std::string, CPLStringList>> checked_metadata(const fs::path& path,
                                                                    const WriteOptions& options) {
  std::vector<std::pair<std::string, CPLStringList>> checked;
  for (const auto& [domain, entries] : options.metadata) {
    if (is_reserved_domain(domain))
      throw_usage_error(path.string(), ": metadata domain ", domain,
                        " is GDAL's own; use creation options instead");
    require_copyable_domain(path, options.format, domain);
    CPLStringList list = domain_entries(path, domain, entries);
    if (domain == "RPC") require_complete_rpc(path, list);
    checked.emplace_back(domain, std::move(list));
  }
  return checked;
}

template <class T>
RasterDescription describe_output(const fs::path& path, const Image<T>& image,
                                  const WriteOptions& options) {
  RasterDescription description;
  description.geotransform = options.geotransform;
  description.crs = parse_crs(path, options.crs);
  description.nodata = nodata_for<T>(path, options);
  description.band_descriptions =
      checked_band_descriptions(path, options.band_descriptions, image.bands());
  description.metadata = checked_metadata(path, options);
  return description;
}

void apply_description(const fs::path& path, GDALDatasetH dataset,
                       const RasterDescription& description) {
  GdalErrorCapture errors;
  if (description.geotransform) {
    std::array<double, 6> geotransform = *description.geotransform;
    GDALSetGeoTransform(dataset, geotransform.data());
  }
  if (description.crs) GDALSetSpatialRef(dataset, description.crs.get());
  for (int b = 1; b <= GDALGetRasterCount(dataset); ++b) {
    GDALRasterBandH band = GDALGetRasterBand(dataset, b);
    if (description.nodata) GDALSetRasterNoDataValue(band, *description.nodata);
    if (!description.band_descriptions.empty())
      GDALSetDescription(band, description.band_descriptions[b - 1].c_str());
  }
  for (const auto& [domain, entries] : description.metadata)
    GDALSetMetadata(dataset, entries.List(), domain.c_str());
  if (errors.has_failure())
    throw_runtime_error(path.string(), ": cannot set georeferencing or metadata", errors.suffix());
}

// A write that failed because the disk is full is a resource error (exit 4) the user can act
// on; anything else GDAL reports is a runtime error.
[[noreturn]] void throw_write_failure(const fs::path& path, const std::string& what,
                                      const GdalErrorCapture& errors) {
  const std::string details = errors.suffix();
  if (details.find(std::strerror(ENOSPC)) != std::string::npos)
    throw_resource_error(
        path.string(), ": ", what, ": the disk is full; free space on ",
        path.parent_path().empty() ? std::string(".") : path.parent_path().string(),
        " or write elsewhere", details);
  throw_runtime_error(path.string(), ": ", what, details);
}

// Closing writes the last blocks and the TIFF directory: failures (disk full) surface there.
void close_written(const fs::path& path, DatasetHandle& dataset, GdalErrorCapture& errors) {
  dataset.reset();
  if (errors.has_failure()) throw_write_failure(path, "GDAL failed while writing the file", errors);
}

// GTiff: created in place, so every metadata domain goes into the TIFF's GDAL_METADATA tag.
template <class T>
void write_gtiff(const fs::path& path, GDALDriverH driver, const fs::path& temp_path,
                 const Image<T>& image, const RasterDescription& description,
                 const CPLStringList& creation_options) {
  const GDALDataType type = detail::gdal_type_of<T>();
  GdalErrorCapture errors;
  DatasetHandle dataset(GDALCreate(driver, temp_path.c_str(), image.width(), image.height(),
                                   image.bands(), type, creation_options.List()));
  if (!dataset) throw_write_failure(path, "GDAL could not create the file", errors);
  apply_description(path, dataset.get(), description);
  // Band-sequential buffer: GDAL's default spacings for a band-by-band layout. GF_Write only
  // reads the buffer, whatever its pointer type says.
  const CPLErr status = GDALDatasetRasterIO(
      dataset.get(), GF_Write, 0, 0, image.width(), image.height(), const_cast<T*>(image.data()),
      image.width(), image.height(), type, image.bands(), nullptr, 0, 0, 0);
  if (status != CE_None) throw_write_failure(path, "GDAL could not write the pixels", errors);
  close_written(path, dataset, errors);
}

// A MEM dataset whose bands point into the image: no copy of the pixels. MEM takes a mutable
// pointer, but the dataset is only ever the *source* of CreateCopy, so nothing writes to it.
template <class T>
DatasetHandle memory_view(const fs::path& path, const Image<T>& image) {
  const GDALDataType type = detail::gdal_type_of<T>();
  GdalErrorCapture errors;
  DatasetHandle dataset(
      GDALCreate(GDALGetDriverByName("MEM"), "", image.width(), image.height(), 0, type, nullptr));
  if (!dataset)
    throw_runtime_error(path.string(), ": cannot create an in-memory dataset", errors.suffix());
  for (int b = 0; b < image.bands(); ++b) {
    char pointer[64];
    std::snprintf(pointer, sizeof(pointer), "%p",
                  static_cast<void*>(const_cast<T*>(image.band_data(b))));
    CPLStringList band_options;
    band_options.SetNameValue("DATAPOINTER", pointer);
    band_options.SetNameValue("PIXELOFFSET", std::to_string(sizeof(T)).c_str());
    band_options.SetNameValue("LINEOFFSET", std::to_string(sizeof(T) * image.width()).c_str());
    if (GDALAddBand(dataset.get(), type, band_options.List()) != CE_None)
      throw_runtime_error(path.string(), ": cannot wrap band ", b + 1, " for writing",
                          errors.suffix());
  }
  return dataset;
}

// COG: the driver only copies, from an in-memory view of the image.
template <class T>
void write_cog(const fs::path& path, GDALDriverH driver, const fs::path& temp_path,
               const Image<T>& image, const RasterDescription& description,
               CPLStringList creation_options) {
#if GDAL_VERSION_NUM >= GDAL_COMPUTE_VERSION(3, 8, 0)
  if (!creation_options.FetchNameValue("COPY_SRC_MDD"))
    creation_options.SetNameValue("COPY_SRC_MDD", "YES");
#endif
  DatasetHandle source = memory_view(path, image);
  apply_description(path, source.get(), description);
  GdalErrorCapture errors;
  DatasetHandle written(GDALCreateCopy(driver, temp_path.c_str(), source.get(), FALSE,
                                       creation_options.List(), nullptr, nullptr));
  if (!written) throw_write_failure(path, "GDAL could not write the file", errors);
  close_written(path, written, errors);
}

}  // namespace

template <class T>
void write_raster(const fs::path& path, const Image<T>& image, const WriteOptions& options) {
  ensure_gdal_registered();
  if (image.empty())
    throw_usage_error(path.string(), ": cannot write an empty image (", image.width(), "x",
                      image.height(), ", ", image.bands(), " bands)");
  GDALDriverH driver = output_driver(path, options.format);
  const CPLStringList creation = resolve_creation_options(
      path, options, std::is_floating_point_v<T>, image.width(), image.height());
  validate_creation_options(path, driver, creation);
  const RasterDescription description = describe_output(path, image, options);

  RasterOutput output(path);
  if (options.format == "COG")
    write_cog(path, driver, output.temp_path(), image, description, creation);
  else
    write_gtiff(path, driver, output.temp_path(), image, description, creation);
  output.commit();
}

#define DIASTEREO_IO_INSTANTIATE_WRITE(T) \
  template void write_raster<T>(const fs::path&, const Image<T>&, const WriteOptions&);
DIASTEREO_IO_RASTER_TYPES(DIASTEREO_IO_INSTANTIATE_WRITE)
#undef DIASTEREO_IO_INSTANTIATE_WRITE

}  // namespace diastereo::io
