// ENMAP L1B metadata: one RPC model per spectral band (level_X/product/navigation/RPC/bandID),
// because the two spectrometers see the ground through slightly different geometries. The
// caller must say which band; guessing one would give a camera that is off for the others.

#include <cpl_minixml.h>

#include <cstring>
#include <map>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace detail {
namespace {

const char* kRpcPath = "product.navigation.RPC";

std::map<int, const CPLXMLNode*> band_models(const CPLXMLNode* rpc, const std::string& source) {
  std::map<int, const CPLXMLNode*> bands;
  for (const CPLXMLNode* c = rpc->psChild; c; c = c->psNext) {
    if (c->eType != CXT_Element || std::strcmp(c->pszValue, "bandID") != 0) continue;
    const char* number = xml_value(c, "number");
    if (!number)
      throw_input_error(source, ": an ENMAP level_X.", kRpcPath,
                        ".bandID element has no 'number' attribute");
    const int band = parse_positive_int(number, source, cat("level_X.", kRpcPath, ".bandID"));
    if (!bands.emplace(band, c).second)
      throw_input_error(source, ": ENMAP level_X.", kRpcPath, " holds band ", band, " twice");
  }
  if (bands.empty())
    throw_input_error(source, ": ENMAP level_X.", kRpcPath, " holds no bandID model");
  return bands;
}

const CPLXMLNode* chosen_band(const std::map<int, const CPLXMLNode*>& bands,
                              std::optional<int> band, const std::string& source) {
  const int first = bands.begin()->first, last = bands.rbegin()->first;
  const std::string range = cat("bands ", first, "-", last);
  if (!band)
    throw_usage_error(source, ": ENMAP file holds ", bands.size(), " RPC models (", range,
                      "); choose one with the model index (the band number)");
  const auto it = bands.find(*band);
  if (it == bands.end())
    throw_usage_error(source, ": ENMAP file has no RPC model for band ", *band, "; it holds ",
                      bands.size(), " (", range, ")");
  return it->second;
}

Polynomial enmap_polynomial(const CPLXMLNode* model, const std::string& where, const char* key,
                            const std::string& source) {
  Polynomial p{};
  for (std::size_t i = 0; i < p.size(); ++i) {
    // Two-digit indices: ROW_NUM_01 .. ROW_NUM_20.
    const std::string name = cat(key, "_", i < 9 ? "0" : "", i + 1);
    const char* value = xml_value(model, name);
    if (!value) throw_input_error(source, ": XML element ", where, ".", name, " is missing");
    p[i] = parse_number(value, source, where + "." + name);
  }
  if (xml_value(model, cat(key, "_21")))
    throw_input_error(source, ": XML element ", where, ".", key, "_21 exists; expected 20");
  return p;
}

// VNIR bands come first, then SWIR; both detectors have their own image and size.
std::optional<std::array<int, 2>> band_image_size(const CPLXMLNode* level_x, int band,
                                                  const std::string& source) {
  const char* vnir_channels = xml_value(level_x, "product.image.vnir.channels");
  if (!vnir_channels) return std::nullopt;
  const int vnir = parse_positive_int(vnir_channels, source, "level_X.product.image.vnir.channels");
  const std::string detector = band <= vnir ? "product.image.vnir" : "product.image.swir";
  const char* columns = xml_value(level_x, detector + ".dimension.columns");
  const char* rows = xml_value(level_x, detector + ".dimension.rows");
  if (!columns || !rows) return std::nullopt;
  return std::array<int, 2>{
      parse_positive_int(columns, source, "level_X." + detector + ".dimension.columns"),
      parse_positive_int(rows, source, "level_X." + detector + ".dimension.rows")};
}

}  // namespace

RpcModel enmap_from_xml(const CPLXMLNode* level_x, const std::string& source,
                        std::optional<int> band) {
  const CPLXMLNode* rpc = CPLGetXMLNode(const_cast<CPLXMLNode*>(level_x), kRpcPath);
  if (!rpc) throw_input_error(source, ": XML element level_X.", kRpcPath, " is missing");
  const CPLXMLNode* chosen = chosen_band(band_models(rpc, source), band, source);
  const std::string where = cat("level_X.", kRpcPath, ".bandID[number=", *band, "]");

  RpcModel model;
  for (const ScalarField& f : kScalarFields) {
    const char* value = xml_value(chosen, f.enmap);
    if (!value) throw_input_error(source, ": XML element ", where, ".", f.enmap, " is missing");
    model.*f.member = parse_number(value, source, where + "." + f.enmap);
  }
  for (const PolynomialField& f : kPolynomialFields)
    model.*f.member = enmap_polynomial(chosen, where, f.enmap, source);
  if (const char* mission = xml_value(level_x, "specific.mission"))
    model.sensor = std::string(trim(mission));
  model.image_size = band_image_size(level_x, *band, source);
  model.format = format_name::kEnmapXml;
  return validated(std::move(model), source);
}

}  // namespace detail

RpcModel read_enmap_xml(const std::filesystem::path& path, std::optional<int> band) {
  const std::string source = path.string();
  const detail::XmlDocument document = detail::parse_xml(detail::read_file(path), source);
  const CPLXMLNode* root = detail::xml_root_element(document.get());
  if (detail::xml_name(root) != "level_X")
    throw_input_error(source, ": XML root element is <", detail::xml_name(root),
                      ">; an ENMAP metadata file has <level_X>");
  return detail::enmap_from_xml(root, source, band);
}

}  // namespace diastereo::rpc
