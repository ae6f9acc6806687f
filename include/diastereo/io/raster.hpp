#pragma once
// Raster files through GDAL (docs/architecture.md §4, §6): information, windowed reads into
// band-sequential Image<T>, and atomic GeoTIFF / COG writes. Every failure is a diastereo::Error
// whose message names the file; GDAL's own messages are folded into it, never printed.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/io/output_format.hpp"

namespace diastereo::io {

// The pixel type of a band as stored in the file. Int8 is GDAL 3.6's signed Byte
// (IMAGE_STRUCTURE PIXELTYPE=SIGNEDBYTE); Complex covers every complex GDAL type.
enum class PixelType {
  UInt8,
  Int8,
  UInt16,
  Int16,
  UInt32,
  Int32,
  UInt64,
  Int64,
  Float32,
  Float64,
  Complex,
  Unknown
};
const char* to_string(PixelType type);  // "uint8", "float32", ...

struct BandInfo {
  PixelType type = PixelType::Unknown;
  std::optional<double> nodata;  // as declared by the file; may be NaN
  std::string description;
};

// Metadata: domain → key → value. Domain "" is GDAL's default domain. An "xml:..." domain holds
// one document, stored under the key "".
using MetadataDomains = std::map<std::string, std::map<std::string, std::string>>;

struct RasterInfo {
  std::filesystem::path path;
  std::string driver;  // GDAL short name, e.g. "GTiff"
  int width = 0;
  int height = 0;
  std::vector<BandInfo> bands;
  std::optional<std::array<double, 6>> geotransform;  // GDAL order, pixel corners
  std::string crs_wkt;                                // WKT2:2019; empty when there is no CRS
  std::optional<int> epsg;                            // when the CRS is identified as EPSG:n
  std::vector<std::string> metadata_domains;          // every domain the file has
  MetadataDomains metadata;                           // only the domains that were asked for

  int band_count() const { return static_cast<int>(bands.size()); }
};

// Opens `path` and describes it; `metadata_domains` lists the domains to fill in `metadata`
// (e.g. {"", "RPC", "IMAGE_STRUCTURE"}). Error(Input) when the file is missing or not a raster.
RasterInfo raster_info(const std::filesystem::path& path,
                       const std::vector<std::string>& metadata_domains = {});

// The value range of one band from a sample of its pixels (GDAL's approximate min/max: an
// overview, or every n-th block; never the whole of a large image), its nodata excluded;
// nullopt when no sampled pixel has data. Error(Input) as raster_info.
std::optional<std::array<double, 2>> sampled_value_range(const std::filesystem::path& path,
                                                         int band = 1);

struct ReadOptions {
  std::vector<int> bands{};        // 1-based, in the order wanted; empty = all bands
  std::optional<Window> window{};  // empty = the whole image
};

// Any integer or real band into float32; a band's declared nodata value becomes NaN (compared
// exactly in the band's own type). Errors: missing file / not a raster / complex bands / band
// out of range / window outside the image: Input; empty window: Usage; allocation: Resource.
Image<float> read_raster(const std::filesystem::path& path, const ReadOptions& options = {});

// The values as they are, in T, without NaN conversion. Refuses (Input) a band whose type does
// not convert to T without loss (e.g. uint16 into uint8, int32 into float), rather than clamp.
// Instantiated for uint8, uint16, int16, uint32, int32, float and double.
template <class T>
Image<T> read_raster_as(const std::filesystem::path& path, const ReadOptions& options = {});

struct WriteOptions {
  std::optional<std::array<double, 6>> geotransform{};
  std::string crs{};  // anything OGR's SetFromUserInput takes: "EPSG:32617", WKT, PROJ string
  // "KEY=VALUE" creation options of the driver; they override our defaults. Validated against
  // the driver first, so a typo is an Error(Usage) instead of a GDAL warning.
  std::vector<std::string> creation_options{};
  // Declared on every band. Float images default to NaN (docs/architecture.md §3); integer images
  // have none unless given, and the value must be representable in the pixel type.
  std::optional<double> nodata{};
  // "RPC" must hold a complete RPC00B set (GDAL writes it as the GeoTIFF RPC tag). Default-domain
  // and other domains go into the TIFF's GDAL_METADATA tag.
  MetadataDomains metadata{};
  std::vector<std::string> band_descriptions{};  // empty, or one per band
  std::string format = "GTiff";                  // "GTiff" or "COG"

  // Takes the driver and the creation options a tool's --of / --co chose.
  void use(const OutputFormat& output) {
    format = output.format;
    creation_options = output.creation_options;
  }
};

// Writes a GeoTIFF (defaults: tiled 256×256 when the image is at least that large, DEFLATE with
// predictor 2 for integers and 3 for floats, BIGTIFF=IF_SAFER) or a COG, atomically: the file
// appears under `path` only once complete. Side files GDAL left under the temporary name are
// moved along; stale X.aux.xml / X.ovr / X.msk of a replaced file are removed.
// Instantiated for uint8, uint16, int16, uint32, int32, float and double.
template <class T>
void write_raster(const std::filesystem::path& path, const Image<T>& image,
                  const WriteOptions& options = {});

#define DIASTEREO_IO_RASTER_TYPES(X) \
  X(std::uint8_t)                    \
  X(std::uint16_t)                   \
  X(std::int16_t)                    \
  X(std::uint32_t)                   \
  X(std::int32_t)                    \
  X(float)                           \
  X(double)

#define DIASTEREO_IO_DECLARE_RASTER(T)                                                          \
  extern template Image<T> read_raster_as<T>(const std::filesystem::path&, const ReadOptions&); \
  extern template void write_raster<T>(const std::filesystem::path&, const Image<T>&,           \
                                       const WriteOptions&);
DIASTEREO_IO_RASTER_TYPES(DIASTEREO_IO_DECLARE_RASTER)
#undef DIASTEREO_IO_DECLARE_RASTER

}  // namespace diastereo::io
