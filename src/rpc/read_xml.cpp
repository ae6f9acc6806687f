// The XML RPC formats of DigitalGlobe (ISD) and Airbus (DIMAP), parsed with GDAL's minixml so
// no XML library is added for them.
//
// DIMAP pixel origin — what GDAL does, for comparison (our readers never go through it for a
// standalone XML file, but read_rpc_from_raster does for an image with an RPC_*.XML beside it):
//  - Airbus' PHR and SPOT 6/7 RPCs put the centre of the first pixel at (1, 1). GDAL's
//    GDALMDReaderPleiades::LoadRPCXmlFile (gcore/mdreader/reader_pleiades.cpp), which both the
//    DIMAP driver and the GTiff/JP2 sidecar lookup use, subtracts the origin from LINE_OFF and
//    SAMP_OFF and nothing else. Up to GDAL 3.6 the origin is 1 unless the file's
//    ImagetoGround_Validity_Domain.FIRST_COL says otherwise (GDAL PR #5725, for Pléiades Neo);
//    since 3.7.1 it comes from the metadata profile: 1 for PHR and SPOT, 0 for PNEO (GDAL PR
//    #7653, after issue #5716 where Airbus confirmed PNEO counts from 0).
//  - Checked with the GDAL 3.6.2 this project builds against: rpc_PLEIADES.xml (LINE_OFF
//    18088.5, SAMP_OFF 20000.5) opened as RPC_*.XML beside an IMG_*.TIF, and through a minimal
//    DIM_*.XML with the DIMAP driver, gives LINE_OFF=18087.5 and SAMP_OFF=19999.5 in the "RPC"
//    domain. read_test's GdalShiftsDimapOffsetsLikeWeDo re-checks it on every build.
//  - GDAL's GeoTIFF RPC tag reader (GTiffDatasetReadRPCTag, frmts/gtiff) copies the 92 doubles
//    of the tag unchanged (printed with %.15g); no origin shift. Seen on pleiades_pair/img_01.tif:
//    the raw tag's LINE_OFF 19403.5 is GDAL's LINE_OFF.
// So an image with a DIMAP sidecar, read through GDAL, and the same XML read here agree.

#include <cpl_error.h>
#include <cpl_minixml.h>

#include <cstring>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace detail {
namespace {

// GDAL reports XML syntax errors through its error handler; collect the message instead of
// letting it print.
class QuietGdalErrors {
 public:
  QuietGdalErrors() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdalErrors() { CPLPopErrorHandler(); }
  QuietGdalErrors(const QuietGdalErrors&) = delete;
  QuietGdalErrors& operator=(const QuietGdalErrors&) = delete;
  std::string last_message() const { return CPLGetLastErrorMsg(); }
};

const CPLXMLNode* node(const CPLXMLNode* parent, const std::string& path) {
  return CPLGetXMLNode(const_cast<CPLXMLNode*>(parent), path.c_str());
}

// `where` is the path of `parent` in the document, so the message shows the full path.
std::string required_value(const CPLXMLNode* parent, const std::string& path,
                           const std::string& where, const std::string& source) {
  const char* value = xml_value(parent, path);
  if (!value) throw_input_error(source, ": XML element ", where, ".", path, " is missing");
  return value;
}

const CPLXMLNode* required_node(const CPLXMLNode* parent, const std::string& path,
                                const std::string& where, const std::string& source) {
  const CPLXMLNode* found = node(parent, path);
  if (!found) throw_input_error(source, ": XML element ", where, ".", path, " is missing");
  return found;
}

// ---------------------------------------------------------------- DigitalGlobe

// The text of every <item> child of a DigitalGlobe <...List>, joined: the 20 numbers come in
// one element in the files we know, but nothing forbids one element per number.
std::string list_text(const CPLXMLNode* list, const char* item) {
  std::string text;
  for (const CPLXMLNode* c = list->psChild; c; c = c->psNext) {
    if (c->eType != CXT_Element || std::strcmp(c->pszValue, item) != 0) continue;
    if (const char* v = CPLGetXMLValue(const_cast<CPLXMLNode*>(c), "", nullptr))
      text.append(v).push_back(' ');
  }
  return text;
}

std::optional<std::array<int, 2>> digitalglobe_image_size(const CPLXMLNode* isd,
                                                          const std::string& source) {
  const char* columns = xml_value(isd, "IMD.NUMCOLUMNS");
  const char* rows = xml_value(isd, "IMD.NUMROWS");
  if (!columns || !rows) return std::nullopt;
  return std::array<int, 2>{parse_positive_int(columns, source, "isd.IMD.NUMCOLUMNS"),
                            parse_positive_int(rows, source, "isd.IMD.NUMROWS")};
}

// ---------------------------------------------------------------- DIMAP

struct DimapLayout {
  const char* ground_to_image;  // our forward coefficients
  const char* image_to_ground;  // our InverseCoefficients
};
constexpr DimapLayout kDimapV2{"Inverse_Model", "Direct_Model"};
constexpr DimapLayout kDimapV3{"GroundtoImage_Values", "ImagetoGround_Values"};

const std::string kGlobalRfm = "Dimap_Document.Rational_Function_Model.Global_RFM";

// First-pixel-centre coordinate of the vendor's convention (see the note at the top).
double dimap_pixel_origin(const std::string& profile) {
  return profile.rfind("PNEO", 0) == 0 ? 0.0 : 1.0;
}

std::string sensor_from_profile(const std::string& profile) {
  if (profile == "PHR_SENSOR") return "PHR";
  if (profile == "S6_SENSOR") return "SPOT6";
  if (profile == "S7_SENSOR") return "SPOT7";
  if (profile == "PNEO_SENSOR") return "PNEO";
  return "";
}

Polynomial dimap_polynomial(const CPLXMLNode* model, const std::string& where, const char* key,
                            const std::string& source) {
  Polynomial p{};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::string name = cat(key, "_", i + 1);
    p[i] = parse_number(required_value(model, name, where, source), source, where + "." + name);
  }
  if (xml_value(model, cat(key, "_21")))
    throw_input_error(source, ": XML element ", where, ".", key, "_21 exists; expected 20 ", key,
                      " coefficients");
  return p;
}

InverseCoefficients dimap_inverse(const CPLXMLNode* model, const std::string& where,
                                  const std::string& source) {
  // Image → ground: the SAMP_* polynomials give longitude, the LINE_* ones latitude.
  InverseCoefficients inv;
  inv.lon_num = dimap_polynomial(model, where, "SAMP_NUM_COEFF", source);
  inv.lon_den = dimap_polynomial(model, where, "SAMP_DEN_COEFF", source);
  inv.lat_num = dimap_polynomial(model, where, "LINE_NUM_COEFF", source);
  inv.lat_den = dimap_polynomial(model, where, "LINE_DEN_COEFF", source);
  return inv;
}

RpcModel dimap_rfm(const CPLXMLNode* rfm, const std::string& profile, const std::string& source) {
  const DimapLayout layout = node(rfm, kDimapV2.ground_to_image) ? kDimapV2 : kDimapV3;
  const CPLXMLNode* forward = node(rfm, layout.ground_to_image);
  if (!forward)
    throw_input_error(source, ": XML element ", kGlobalRfm, ".", kDimapV2.ground_to_image,
                      " (DIMAP v2) or ", kDimapV3.ground_to_image,
                      " (DIMAP v3) is missing; expected the ground-to-image coefficients");
  const std::string where = kGlobalRfm + "." + layout.ground_to_image;
  const std::string validity_where = kGlobalRfm + ".RFM_Validity";
  const CPLXMLNode* validity = required_node(rfm, "RFM_Validity", kGlobalRfm, source);

  RpcModel model;
  for (const ScalarField& f : kScalarFields)
    model.*f.member = parse_number(required_value(validity, f.gdal, validity_where, source), source,
                                   validity_where + "." + f.gdal);
  const double origin = dimap_pixel_origin(profile);
  model.row_offset -= origin;
  model.col_offset -= origin;
  for (const PolynomialField& f : kPolynomialFields)
    model.*f.member = dimap_polynomial(forward, where, f.gdal, source);
  if (const CPLXMLNode* backward = node(rfm, layout.image_to_ground))
    model.inverse = dimap_inverse(backward, kGlobalRfm + "." + layout.image_to_ground, source);
  model.sensor = sensor_from_profile(profile);
  model.format = format_name::kDimapXml;
  return model;
}

std::string dimap_profile(const CPLXMLNode* dimap_document) {
  const char* profile = xml_value(dimap_document, "Metadata_Identification.METADATA_PROFILE");
  return profile ? std::string(trim(profile)) : std::string();
}

// MISSION + MISSION_INDEX of a DIM_*.XML product ("PHR" + "1A"), empty when absent.
std::string dimap_product_mission(const CPLXMLNode* dimap_document) {
  const char* mission =
      xml_value(dimap_document, "Dataset_Sources.Source_Identification.Strip_Source.MISSION");
  if (!mission) return "";
  const char* index =
      xml_value(dimap_document, "Dataset_Sources.Source_Identification.Strip_Source.MISSION_INDEX");
  return std::string(trim(mission)) + (index ? std::string(trim(index)) : "");
}

// A DIM_*.XML product names its RPC file under Geoposition; an RPC_*.XML has the model itself.
std::optional<std::filesystem::path> dimap_rpc_component(const CPLXMLNode* dimap_document,
                                                         const std::filesystem::path& path) {
  const CPLXMLNode* models =
      node(dimap_document, "Geoposition.Geoposition_Models.Rational_Function_Model");
  if (!models) return std::nullopt;
  for (const CPLXMLNode* c = models->psChild; c; c = c->psNext) {
    if (c->eType != CXT_Element || std::strcmp(c->pszValue, "Component") != 0) continue;
    if (const char* href = xml_value(c, "COMPONENT_PATH.href")) return path.parent_path() / href;
  }
  return std::nullopt;
}

}  // namespace

const char* xml_value(const CPLXMLNode* parent, const std::string& path) {
  return CPLGetXMLValue(const_cast<CPLXMLNode*>(parent), path.c_str(), nullptr);
}

void XmlDeleter::operator()(CPLXMLNode* n) const {
  CPLDestroyXMLNode(n);
}

XmlDocument parse_xml(const std::string& content, const std::string& source) {
  QuietGdalErrors quiet;
  // The view is a suffix of `content`, so its data() is still NUL-terminated.
  XmlDocument document(CPLParseXMLString(without_utf8_bom(content).data()));
  if (!document) {
    const std::string why = quiet.last_message();
    throw_input_error(source, ": invalid XML", why.empty() ? "" : ": ", why);
  }
  return document;
}

const CPLXMLNode* xml_root_element(const CPLXMLNode* document) {
  for (const CPLXMLNode* n = document; n; n = n->psNext)
    if (n->eType == CXT_Element && n->pszValue[0] != '?' && n->pszValue[0] != '!') return n;
  return nullptr;
}

std::string xml_name(const CPLXMLNode* element) {
  return element ? element->pszValue : "";
}

RpcModel digitalglobe_from_xml(const CPLXMLNode* isd, const std::string& source) {
  const CPLXMLNode* image = required_node(isd, "RPB.IMAGE", "isd", source);
  const std::string where = "isd.RPB.IMAGE";
  RpcModel model;
  for (const ScalarField& f : kScalarFields)
    model.*f.member = parse_number(required_value(image, f.digitalglobe, where, source), source,
                                   where + "." + f.digitalglobe);
  for (const PolynomialField& f : kPolynomialFields) {
    const std::string list_name = std::string(f.digitalglobe) + "List";
    const CPLXMLNode* list = required_node(image, list_name, where, source);
    model.*f.member = parse_coefficients(list_text(list, f.digitalglobe), source,
                                         where + "." + list_name + "." + f.digitalglobe);
  }
  const char* satid = xml_value(isd, "RPB.SATID");
  if (!satid) satid = xml_value(isd, "IMD.IMAGE.SATID");
  if (satid) model.sensor = std::string(trim(satid));
  model.image_size = digitalglobe_image_size(isd, source);
  model.format = format_name::kDigitalGlobeXml;
  return validated(std::move(model), source);
}

RpcModel dimap_from_xml(const CPLXMLNode* dimap_document, const std::filesystem::path& path) {
  const std::string source = path.string();
  if (const CPLXMLNode* rfm = node(dimap_document, "Rational_Function_Model.Global_RFM"))
    return validated(dimap_rfm(rfm, dimap_profile(dimap_document), source), source);

  const std::optional<std::filesystem::path> rpc_file = dimap_rpc_component(dimap_document, path);
  if (!rpc_file)
    throw_input_error(source, ": DIMAP document has no ", kGlobalRfm,
                      " and its Geoposition names no RPC file; expected an RPC_*.XML or a "
                      "DIM_*.XML product");
  // Only one level of indirection: the named file must hold the model itself.
  const std::string rpc_source = rpc_file->string();
  const XmlDocument rpc_document = parse_xml(read_file(*rpc_file), rpc_source);
  const CPLXMLNode* rpc_root = xml_root_element(rpc_document.get());
  const CPLXMLNode* rfm = node(rpc_root, "Rational_Function_Model.Global_RFM");
  if (xml_name(rpc_root) != "Dimap_Document" || !rfm)
    throw_input_error(rpc_source, " (the RPC file ", source,
                      " names): expected a DIMAP RPC file "
                      "with ",
                      kGlobalRfm);
  RpcModel model = validated(dimap_rfm(rfm, dimap_profile(rpc_root), rpc_source), rpc_source);
  if (const std::string mission = dimap_product_mission(dimap_document); !mission.empty())
    model.sensor = mission;
  return model;
}

}  // namespace detail

RpcModel read_digitalglobe_xml(const std::filesystem::path& path) {
  const std::string source = path.string();
  const detail::XmlDocument document = detail::parse_xml(detail::read_file(path), source);
  const CPLXMLNode* root = detail::xml_root_element(document.get());
  if (detail::xml_name(root) != "isd")
    throw_input_error(source, ": XML root element is <", detail::xml_name(root),
                      ">; a DigitalGlobe RPC file has <isd>");
  return detail::digitalglobe_from_xml(root, source);
}

RpcModel read_dimap_xml(const std::filesystem::path& path) {
  const std::string source = path.string();
  const detail::XmlDocument document = detail::parse_xml(detail::read_file(path), source);
  const CPLXMLNode* root = detail::xml_root_element(document.get());
  if (detail::xml_name(root) != "Dimap_Document")
    throw_input_error(source, ": XML root element is <", detail::xml_name(root),
                      ">; a DIMAP file has <Dimap_Document>");
  return detail::dimap_from_xml(root, path);
}

}  // namespace diastereo::rpc
