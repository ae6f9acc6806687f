#pragma once
// Readers of RPC camera files. Every reader returns a validated RpcModel in our conventions
// (docs/architecture.md §3: 0-based pixel centres), so DIMAP's 1-based offsets are converted here
// and nowhere else. Every failure is an Error of kind Input naming the file and the field,
// except a wrong or missing model choice (ReadOptions::model_index), which is a Usage error.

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
}  // namespace format_name

struct ReadOptions {
  // Which model of a file that holds several: for ENMAP the band number, 1-based. A file with
  // one model accepts no index or 1.
  std::optional<int> model_index;
};

// Detects the format from the content, not the name: JSON ('{'), XML by its root element
// (isd, Dimap_Document, level_X), "KEY: value" RPC text, RPB, and otherwise whatever GDAL opens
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
// .RPB, _RPC.TXT and DIMAP sidecars GDAL finds itself. Sets image_size from the raster.
RpcModel read_rpc_from_raster(const std::filesystem::path& image);

// Standalone "KEY: value" files (_RPC.TXT, IKONOS, Planet, SkySat): units after a value are
// allowed, coefficients come as LINE_NUM_COEFF_1..20 (one per line) or as one line of 20,
// ERR_BIAS / ERR_RAND and unknown keys are ignored, a repeated key is an error.
RpcModel read_rpc_text(const std::filesystem::path& path);

// Standalone DigitalGlobe .RPB ("lineOffset = 10108;", "lineNumCoef = ( a, b, ... );").
RpcModel read_rpb(const std::filesystem::path& path);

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
