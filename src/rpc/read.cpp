// Picks the reader from what the file holds, not from its name: vendors and users rename RPC
// files freely (.txt, .TXT, .rpc, .xml), and an extension says nothing about which XML it is.

#include "diastereo/rpc/read.hpp"

#include <cpl_minixml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/json.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace {

namespace fs = std::filesystem;

enum class Content { Empty, Binary, Json, Xml, OssimGeom, RpcText, Rpb, OtherText };

// Enough to classify every RPC text format; large images are never read whole.
constexpr std::size_t kSniffBytes = 64 * 1024;

std::string file_prefix(const fs::path& path) {
  detail::require_readable_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path.string(), ": cannot be opened for reading");
  std::string prefix(kSniffBytes, '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  prefix.resize(static_cast<std::size_t>(in.gcount()));
  return prefix;
}

// Text has no NUL and almost no control characters; ISO-8859-1 and UTF-8 bytes above 127 are
// fine. Random or image bytes fail this within the first few hundred bytes.
bool looks_binary(std::string_view bytes) {
  std::size_t control = 0;
  for (const char ch : bytes) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == 0) return true;
    if ((c < 32 && c != '\t' && c != '\n' && c != '\r' && c != '\f') || c == 127) ++control;
  }
  return control * 100 > bytes.size();
}

std::string leading_identifier(std::string_view line) {
  std::size_t n = 0;
  while (n < line.size() && (std::isalnum(static_cast<unsigned char>(line[n])) || line[n] == '_'))
    ++n;
  return std::string(line.substr(0, n));
}

bool is_rpc_text_key(const std::string& key) {
  for (const detail::ScalarField& f : detail::kScalarFields)
    if (key == f.gdal) return true;
  for (const detail::PolynomialField& f : detail::kPolynomialFields)
    if (key.rfind(f.gdal, 0) == 0) return true;
  return key == "ERR_BIAS" || key == "ERR_RAND";
}

bool is_rpb_key(std::string key) {
  std::transform(key.begin(), key.end(), key.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static constexpr std::array<std::string_view, 6> kKeys{"satid",   "bandid",     "specid",
                                                         "errbias", "lineoffset", "begin_group"};
  return std::find(kKeys.begin(), kKeys.end(), key) != kKeys.end();
}

// The first non-empty lines decide: "LINE_OFF: ..." style keys, or "lineOffset = ..." ones.
Content classify_text(std::string_view text) {
  constexpr int kLinesToLook = 8;
  int looked = 0;
  for (std::size_t start = 0; start < text.size() && looked < kLinesToLook;) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line = detail::trim(text.substr(start, end - start));
    start = end + 1;
    if (line.empty()) continue;
    ++looked;
    const std::string key = leading_identifier(line);
    const std::string_view rest = detail::trim(line.substr(key.size()));
    if (!rest.empty() && rest.front() == ':' && is_rpc_text_key(key)) return Content::RpcText;
    if (!rest.empty() && rest.front() == '=' && is_rpb_key(key)) return Content::Rpb;
  }
  return Content::OtherText;
}

Content classify(std::string_view prefix) {
  if (detail::trim(prefix).empty()) return Content::Empty;
  if (looks_binary(prefix)) return Content::Binary;
  const std::string_view text = detail::trim(detail::without_utf8_bom(prefix));
  if (text.front() == '{' || text.front() == '[') return Content::Json;
  if (text.front() == '<') return Content::Xml;
  if (detail::looks_like_ossim_keyword_list(text)) return Content::OssimGeom;
  return classify_text(text);
}

[[noreturn]] void throw_unsupported(const std::string& source, const std::string& why) {
  throw_input_error(source, ": unsupported RPC format (", why,
                    "). Supported formats: ", supported_formats_text());
}

RpcModel read_xml_rpc(const fs::path& path, const ReadOptions& options) {
  const std::string source = path.string();
  const detail::XmlDocument document = detail::parse_xml(detail::read_file(path), source);
  const CPLXMLNode* root = detail::xml_root_element(document.get());
  const std::string name = detail::xml_name(root);
  if (name == "level_X") return detail::enmap_from_xml(root, source, options.model_index);
  if (name == "isd") {
    detail::require_single_model(options.model_index, source, format_name::kDigitalGlobeXml);
    return detail::digitalglobe_from_xml(root, source);
  }
  if (name == "Dimap_Document") {
    detail::require_single_model(options.model_index, source, format_name::kDimapXml);
    return detail::dimap_from_xml(root, path);
  }
  throw_unsupported(source,
                    cat("XML root element <", name, ">, not <isd>, <Dimap_Document> or <level_X>"));
}

RpcModel read_single_model(const fs::path& path, const ReadOptions& options, const char* format,
                           RpcModel (*reader)(const fs::path&)) {
  detail::require_single_model(options.model_index, path.string(), format);
  return reader(path);
}

// Not a text format we know: perhaps an image whose RPCs GDAL can read. A file GDAL opens
// without RPCs keeps GDAL's more precise error; one it cannot open is an unsupported format.
RpcModel read_through_gdal(const fs::path& path, const ReadOptions& options, Content content) {
  detail::require_single_model(options.model_index, path.string(), format_name::kGdalMetadata);
  if (std::optional<RpcModel> model = detail::rpc_from_gdal_raster(path)) return *model;
  throw_unsupported(path.string(), content == Content::Binary
                                       ? "binary content that GDAL cannot open as a raster"
                                       : "text that is neither JSON, XML, 'KEY: value' RPC "
                                         "text nor RPB, and not a raster GDAL opens");
}

}  // namespace

std::string supported_formats_text() {
  return "JSON (rpcm keys: DFC2019 files, diastereo.rpc sidecars); DigitalGlobe XML "
         "(<isd><RPB>); DIMAP XML (Pleiades, SPOT 6/7, Pleiades Neo: RPC_*.XML or DIM_*.XML); "
         "ENMAP metadata XML (one model per band); RPC text 'KEY: value' (_RPC.TXT, IKONOS, "
         "Planet, SkySat); DigitalGlobe .RPB; OSSIM keyword list (.geom: OTB, CARS, shareloc); "
         "any image GDAL reads RPCs from (GeoTIFF or NITF RPC tags, .RPB or _RPC.TXT beside "
         "it), or with a .geom beside it";
}

RpcModel read_rpc(const fs::path& path, const ReadOptions& options) {
  const std::string source = path.string();
  const Content content = classify(file_prefix(path));
  switch (content) {
    case Content::Empty:
      throw_input_error(source, ": file is empty; expected an RPC file. Supported formats: ",
                        supported_formats_text());
    case Content::Json:
      return read_single_model(path, options, format_name::kRpcmJson, read_rpc_json);
    case Content::Xml: return read_xml_rpc(path, options);
    case Content::RpcText:
      return read_single_model(path, options, format_name::kRpcText, read_rpc_text);
    case Content::Rpb: return read_single_model(path, options, format_name::kRpb, read_rpb);
    case Content::OssimGeom:
      return read_single_model(path, options, format_name::kOssimGeom, read_ossim_geom);
    case Content::Binary:
    case Content::OtherText: break;
  }
  return read_through_gdal(path, options, content);
}

}  // namespace diastereo::rpc
