#pragma once
// What the RPC readers share and the public header does not show: one table of field names
// per format, strict number parsing, file access, and the XML entry points the format detector
// calls with an already parsed document.

#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "diastereo/rpc/model.hpp"

struct CPLXMLNode;

namespace diastereo::rpc::detail {

// One scalar of the model and its name in each format (DIMAP and "KEY: value" text use GDAL's).
struct ScalarField {
  double RpcModel::*member;
  const char* gdal;
  const char* digitalglobe;
  const char* rpb;
  const char* enmap;
};

inline constexpr std::array<ScalarField, 10> kScalarFields{{
    {&RpcModel::row_offset, "LINE_OFF", "LINEOFFSET", "lineOffset", "ROW_OFF"},
    {&RpcModel::col_offset, "SAMP_OFF", "SAMPOFFSET", "sampOffset", "COL_OFF"},
    {&RpcModel::lat_offset, "LAT_OFF", "LATOFFSET", "latOffset", "LAT_OFF"},
    {&RpcModel::lon_offset, "LONG_OFF", "LONGOFFSET", "longOffset", "LONG_OFF"},
    {&RpcModel::alt_offset, "HEIGHT_OFF", "HEIGHTOFFSET", "heightOffset", "HEIGHT_OFF"},
    {&RpcModel::row_scale, "LINE_SCALE", "LINESCALE", "lineScale", "ROW_SCALE"},
    {&RpcModel::col_scale, "SAMP_SCALE", "SAMPSCALE", "sampScale", "COL_SCALE"},
    {&RpcModel::lat_scale, "LAT_SCALE", "LATSCALE", "latScale", "LAT_SCALE"},
    {&RpcModel::lon_scale, "LONG_SCALE", "LONGSCALE", "longScale", "LONG_SCALE"},
    {&RpcModel::alt_scale, "HEIGHT_SCALE", "HEIGHTSCALE", "heightScale", "HEIGHT_SCALE"},
}};

struct PolynomialField {
  Polynomial RpcModel::*member;
  const char* gdal;
  const char* digitalglobe;
  const char* rpb;
  const char* enmap;
};

inline constexpr std::array<PolynomialField, 4> kPolynomialFields{{
    {&RpcModel::row_num, "LINE_NUM_COEFF", "LINENUMCOEF", "lineNumCoef", "ROW_NUM"},
    {&RpcModel::row_den, "LINE_DEN_COEFF", "LINEDENCOEF", "lineDenCoef", "ROW_DEN"},
    {&RpcModel::col_num, "SAMP_NUM_COEFF", "SAMPNUMCOEF", "sampNumCoef", "COL_NUM"},
    {&RpcModel::col_den, "SAMP_DEN_COEFF", "SAMPDENCOEF", "sampDenCoef", "COL_DEN"},
}};

std::string_view trim(std::string_view text);
// Editors on Windows start UTF-8 files with a byte-order mark; no parser expects it.
std::string_view without_utf8_bom(std::string_view text);

// The whole text must be one finite number; a leading '+' is allowed. Errors name `field`.
double parse_number(std::string_view text, const std::string& source, std::string_view field);
// A number optionally followed by a unit word (pixels, degrees, meters, ...).
double parse_quantity(std::string_view text, const std::string& source, std::string_view field);
// Exactly 20 numbers separated by blanks and/or commas.
Polynomial parse_coefficients(std::string_view text, const std::string& source,
                              std::string_view field);
// A strictly positive integer (image sizes).
int parse_positive_int(std::string_view text, const std::string& source, std::string_view field);

// The file's bytes; Input errors for a missing, unreadable or directory path.
std::string read_file(const std::filesystem::path& path);
void require_readable_file(const std::filesystem::path& path);

// Refuses a model index other than 1 for a file that holds a single model.
void require_single_model(std::optional<int> model_index, const std::string& source,
                          const char* format);

RpcModel validated(RpcModel model, const std::string& source);

// "KEY: value" lines (RPC text, OSSIM keyword lists): each key once, its value untrimmed and the
// line it is on; blank lines skipped, any other line without ':' an Input error.
struct Entry {
  std::string value;
  int line = 0;
};
using Entries = std::map<std::string, Entry>;
Entries text_entries(std::string_view content, const std::string& source);
std::string lowercase(std::string_view text);

// Parsers of in-memory content (the detector has read the file already).
RpcModel rpc_text_from_string(std::string_view content, const std::string& source);
RpcModel rpb_from_string(std::string_view content, const std::string& source);
RpcModel ossim_from_string(std::string_view content, const std::string& source);
// A "type:  ossim…" line: an OSSIM keyword list (.geom), whatever else it holds.
bool looks_like_ossim_keyword_list(std::string_view text);

// A parsed XML document, destroyed with it.
struct XmlDeleter {
  void operator()(CPLXMLNode* node) const;
};
using XmlDocument = std::unique_ptr<CPLXMLNode, XmlDeleter>;

XmlDocument parse_xml(const std::string& content, const std::string& source);
// The document's root element (past the <?xml?> declaration and comments), or nullptr.
const CPLXMLNode* xml_root_element(const CPLXMLNode* document);
std::string xml_name(const CPLXMLNode* element);

// nullopt when GDAL cannot open `image` as a raster (its message in *gdal_message); an Input
// error when it opens but has no valid RPC metadata.
std::optional<RpcModel> rpc_from_gdal_raster(const std::filesystem::path& image,
                                             std::string* gdal_message = nullptr);

// <name>.geom (or <name>.tif.geom) beside `image`, when there is one.
std::optional<std::filesystem::path> geom_beside(const std::filesystem::path& image);
// `model`, of the product `image` is a crop of, shifted to the crop (rpc::image_rpc), with the
// image's size.
RpcModel shifted_to_crop(RpcModel model, const std::filesystem::path& image);

// The text of the element or attribute at `path` under `parent`, or nullptr.
const char* xml_value(const CPLXMLNode* parent, const std::string& path);

RpcModel digitalglobe_from_xml(const CPLXMLNode* isd, const std::string& source);
RpcModel dimap_from_xml(const CPLXMLNode* dimap_document, const std::filesystem::path& path);
RpcModel enmap_from_xml(const CPLXMLNode* level_x, const std::string& source,
                        std::optional<int> band);

}  // namespace diastereo::rpc::detail
