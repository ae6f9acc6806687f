#pragma once
// Readers of RPC camera files. Every reader returns a validated RpcModel in our conventions
// (docs/architecture.md §3: 0-based pixel centres), so DIMAP's 1-based offsets are converted here
// and nowhere else. Every failure is an Error of kind Input naming the file and the field,
// except a wrong or missing model choice (ReadOptions::model_index), which is a Usage error.

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "diastereo/rpc/model.hpp"

namespace diastereo::rpc {

// The values readers put in RpcModel::format, so callers can compare without spelling them.
namespace format_name {
inline constexpr const char* kDigitalGlobeXml = "DigitalGlobe XML";
inline constexpr const char* kDimapXml = "DIMAP XML";
inline constexpr const char* kEnmapXml = "ENMAP XML";
inline constexpr const char* kRpcText = "RPC text";
inline constexpr const char* kRpb = "RPB";
inline constexpr const char* kGdalMetadata = "GDAL RPC metadata";
inline constexpr const char* kRpcmJson = "rpcm JSON";
inline constexpr const char* kDiastereoJson = "diastereo RPC JSON";
inline constexpr const char* kOssimGeom = "OSSIM keyword list";
}  // namespace format_name

struct ReadOptions {
  // Which model of a file that holds several: for ENMAP the band number, 1-based. A file with
  // one model accepts no index or 1.
  std::optional<int> model_index;
};

// Detects the format from the content, not the name: JSON ('{'), XML by its root element
// (isd, Dimap_Document, level_X), an OSSIM keyword list ("type: ossim..."), "KEY: value" RPC
// text, RPB, and otherwise whatever GDAL opens
// as a raster with an "RPC" metadata domain. An XML document of another kind (a VRT, say) is
// refused, not handed to GDAL: its RPCs would belong to a derived image, not to a camera file.
RpcModel read_rpc(const std::filesystem::path& path, const ReadOptions& options = {});

// GDAL "RPC" metadata domain: LINE_OFF, SAMP_OFF, LAT_OFF, LONG_OFF, HEIGHT_OFF, the five
// *_SCALE, and LINE_NUM_COEFF / LINE_DEN_COEFF / SAMP_NUM_COEFF / SAMP_DEN_COEFF as 20
// space-separated numbers each. A unit word after a number ("+005124.00 pixels", as GDAL passes
// IKONOS sidecars through) is accepted. `source` names the origin in error messages.
RpcModel rpc_from_metadata(const std::map<std::string, std::string>& metadata,
                           const std::string& source);

// Opens `image` with GDAL and reads its "RPC" domain: GeoTIFF RPC tags, NITF RPC00B, and the
// .RPB, _RPC.TXT and DIMAP sidecars GDAL finds itself. Sets image_size from the raster. Without
// any, an OSSIM keyword list beside it (<name>.geom, as OTB writes it) is read, with the crop
// convention of image_rpc().
RpcModel read_rpc_from_raster(const std::filesystem::path& image);

// The RPC of `image`, from `rpc_file` when one is given, else from the raster itself
// (read_rpc_from_raster). A model read from another file than the image, in a vendor or OSSIM
// format, describes the whole product (rpcm's JSON is the image's own, and so is ours when it
// records a crop_offset: both are taken as they are); when the image is a crop as CNES tools write
// them (no CRS, a geotransform that is a pure pixel offset: origin (x0, y0), pixel size 1, no
// rotation), it is shifted to the crop — crop pixel (x, y) is product pixel (x + x0, y + y0) — and
// crop_offset records (x0, y0).
RpcModel image_rpc(const std::filesystem::path& image, const std::filesystem::path& rpc_file = {});

// The pixel offset of `image` when its geotransform is one (the CNES crop convention above),
// else nullopt (a CRS, a scale, a rotation, or the identity).
std::optional<std::array<double, 2>> crop_pixel_offset(const std::filesystem::path& image);

// Standalone "KEY: value" files (_RPC.TXT, IKONOS, Planet, SkySat): units after a value are
// allowed, coefficients come as LINE_NUM_COEFF_1..20 (one per line) or as one line of 20,
// ERR_BIAS / ERR_RAND and unknown keys are ignored, a repeated key is an error.
RpcModel read_rpc_text(const std::filesystem::path& path);

// Standalone DigitalGlobe .RPB ("lineOffset = 10108;", "lineNumCoef = ( a, b, ... );").
RpcModel read_rpb(const std::filesystem::path& path);

// OSSIM keyword list (.geom: OTB, CARS, shareloc): an ossimRpcModel or one of its RPC sensor
// classes (ossimPleiadesModel, ...), polynomial_format A or B. Another OSSIM model type is an
// Input error naming it.
RpcModel read_ossim_geom(const std::filesystem::path& path);

// DigitalGlobe ISD XML: <isd><RPB><IMAGE>, with SATID as the sensor and the IMD's
// NUMCOLUMNS / NUMROWS as the image size when present.
RpcModel read_digitalglobe_xml(const std::filesystem::path& path);

// DIMAP RPC XML (Pléiades, SPOT 6/7: RPC_*.XML, DIMAP v2; Pléiades Neo: DIMAP v3), or a
// DIM_*.XML product file whose Geoposition names its RPC file. Inverse_Model (v3:
// GroundtoImage_Values) gives the ground → image coefficients, Direct_Model (v3:
// ImagetoGround_Values) the inverse ones. PHR and SPOT count pixels from 1 (one is subtracted
// from the line and sample offsets); PNEO counts from 0. The sensor is the product's MISSION and
// MISSION_INDEX (e.g. "PHR1A") when a DIM file is read, else it comes from the metadata profile
// ("PHR", "SPOT6", "SPOT7", "PNEO").
RpcModel read_dimap_xml(const std::filesystem::path& path);

// ENMAP L1B metadata XML, one model per band under product/navigation/RPC. `band` is required
// (1-based) and must name one of the bands the file holds.
RpcModel read_enmap_xml(const std::filesystem::path& path, std::optional<int> band);

// One line listing what read_rpc accepts; the "unsupported RPC format" error ends with it.
std::string supported_formats_text();

}  // namespace diastereo::rpc
