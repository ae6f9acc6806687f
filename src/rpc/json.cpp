#include "diastereo/rpc/json.hpp"

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace {

using nlohmann::json;

// rpcm's names, which are also our member names.
struct JsonScalar {
  double RpcModel::*member;
  const char* key;
};
constexpr std::array<JsonScalar, 10> kJsonScalars{{
    {&RpcModel::row_offset, "row_offset"},
    {&RpcModel::col_offset, "col_offset"},
    {&RpcModel::lat_offset, "lat_offset"},
    {&RpcModel::lon_offset, "lon_offset"},
    {&RpcModel::alt_offset, "alt_offset"},
    {&RpcModel::row_scale, "row_scale"},
    {&RpcModel::col_scale, "col_scale"},
    {&RpcModel::lat_scale, "lat_scale"},
    {&RpcModel::lon_scale, "lon_scale"},
    {&RpcModel::alt_scale, "alt_scale"},
}};

struct JsonPolynomial {
  Polynomial RpcModel::*member;
  const char* key;
};
constexpr std::array<JsonPolynomial, 4> kJsonPolynomials{{
    {&RpcModel::row_num, "row_num"},
    {&RpcModel::row_den, "row_den"},
    {&RpcModel::col_num, "col_num"},
    {&RpcModel::col_den, "col_den"},
}};

struct JsonInversePolynomial {
  Polynomial InverseCoefficients::*member;
  const char* key;
};
constexpr std::array<JsonInversePolynomial, 4> kJsonInversePolynomials{{
    {&InverseCoefficients::lon_num, "lon_num"},
    {&InverseCoefficients::lon_den, "lon_den"},
    {&InverseCoefficients::lat_num, "lat_num"},
    {&InverseCoefficients::lat_den, "lat_den"},
}};

const json& required(const json& object, const char* key, const std::string& where,
                     const std::string& source) {
  const auto it = object.find(key);
  if (it == object.end()) throw_input_error(source, ": JSON field ", where, key, " is missing");
  return *it;
}

double number(const json& value, const std::string& field, const std::string& source) {
  if (!value.is_number())
    throw_input_error(source, ": JSON field ", field, " is ", value.type_name(),
                      "; expected a number");
  return value.get<double>();
}

Polynomial polynomial(const json& value, const std::string& field, const std::string& source) {
  if (!value.is_array())
    throw_input_error(source, ": JSON field ", field, " is ", value.type_name(),
                      "; expected an array of 20 numbers");
  if (value.size() != 20)
    throw_input_error(source, ": JSON field ", field, " has ", value.size(),
                      " coefficients; expected 20");
  Polynomial p{};
  for (std::size_t i = 0; i < p.size(); ++i)
    p[i] = number(value[i], cat(field, "[", i, "]"), source);
  return p;
}

std::optional<InverseCoefficients> inverse_from_json(const json& rpc, const std::string& where,
                                                     const std::string& source) {
  std::size_t present = 0;
  for (const JsonInversePolynomial& f : kJsonInversePolynomials) present += rpc.contains(f.key);
  if (present == 0) return std::nullopt;
  InverseCoefficients inv;
  for (const JsonInversePolynomial& f : kJsonInversePolynomials)
    inv.*f.member = polynomial(required(rpc, f.key, where, source), where + f.key, source);
  return inv;
}

RpcModel coefficients_from_json(const json& rpc, const std::string& where,
                                const std::string& source) {
  if (!rpc.is_object())
    throw_input_error(source, ": JSON field ", where.empty() ? "(document)" : where, " is ",
                      rpc.type_name(), "; expected an object of RPC coefficients");
  const std::string prefix = where.empty() ? "" : where + ".";
  RpcModel model;
  for (const JsonScalar& f : kJsonScalars)
    model.*f.member = number(required(rpc, f.key, prefix, source), prefix + f.key, source);
  for (const JsonPolynomial& f : kJsonPolynomials)
    model.*f.member = polynomial(required(rpc, f.key, prefix, source), prefix + f.key, source);
  model.inverse = inverse_from_json(rpc, prefix, source);
  return model;
}

std::optional<std::string> optional_string(const json& document, const char* key,
                                           const std::string& source) {
  const auto it = document.find(key);
  if (it == document.end()) return std::nullopt;
  if (!it->is_string())
    throw_input_error(source, ": JSON field ", key, " is ", it->type_name(), "; expected a string");
  return it->get<std::string>();
}

int positive_int(const json& value, const std::string& field, const std::string& source) {
  if (!value.is_number_integer() || value.get<long long>() <= 0 ||
      value.get<long long>() > std::numeric_limits<int>::max())
    throw_input_error(source, ": JSON field ", field, " = ", value.dump(),
                      "; expected a positive integer");
  return value.get<int>();
}

std::optional<std::array<int, 2>> sidecar_image_size(const json& document,
                                                     const std::string& source) {
  const auto it = document.find("image_size");
  if (it == document.end()) return std::nullopt;
  if (!it->is_array() || it->size() != 2)
    throw_input_error(source, ": JSON field image_size = ", it->dump(),
                      "; expected [width, height]");
  return std::array<int, 2>{positive_int((*it)[0], "image_size[0]", source),
                            positive_int((*it)[1], "image_size[1]", source)};
}

// DFC2019 files give the image size as top-level width and height.
std::optional<std::array<int, 2>> dfc_image_size(const json& document, const std::string& source) {
  if (!document.contains("width") || !document.contains("height")) return std::nullopt;
  return std::array<int, 2>{positive_int(document["width"], "width", source),
                            positive_int(document["height"], "height", source)};
}

std::optional<ImageCorrection> sidecar_correction(const json& document, const std::string& source) {
  const auto it = document.find("correction");
  if (it == document.end() || it->is_null()) return std::nullopt;
  if (!it->is_object())
    throw_input_error(source, ": JSON field correction = ", it->dump(),
                      "; expected {\"dx_px\", \"dy_px\", \"reference\"}");
  ImageCorrection c;
  c.dx_px = number(required(*it, "dx_px", "correction.", source), "correction.dx_px", source);
  c.dy_px = number(required(*it, "dy_px", "correction.", source), "correction.dy_px", source);
  c.reference = optional_string(*it, "reference", source).value_or("");
  return c;
}

// Where the model's image sits in the product the model first described (rpc::image_rpc):
// kept, so that a sidecar of a crop's model is not shifted to the crop a second time.
std::optional<std::array<double, 2>> sidecar_crop_offset(const json& document,
                                                         const std::string& source) {
  const auto it = document.find("crop_offset");
  if (it == document.end() || it->is_null()) return std::nullopt;
  if (!it->is_array() || it->size() != 2)
    throw_input_error(source, ": JSON field crop_offset = ", it->dump(), "; expected [x, y]");
  return std::array<double, 2>{number((*it)[0], "crop_offset[0]", source),
                               number((*it)[1], "crop_offset[1]", source)};
}

void check_schema(const json& document, const std::string& source) {
  const json& schema = document["schema"];
  if (!schema.is_string() || schema.get<std::string>() != kRpcJsonSchema)
    throw_input_error(source, ": JSON field schema = ", schema.dump(), "; expected \"",
                      kRpcJsonSchema, "\" (an RPC sidecar)");
  const auto version = document.find("schema_version");
  if (version == document.end())
    throw_input_error(source, ": JSON field schema_version is missing");
  if (!version->is_number_integer() || version->get<long long>() != kRpcJsonSchemaVersion)
    throw_input_error(source, ": JSON field schema_version = ", version->dump(),
                      " is not supported; this build reads version ", kRpcJsonSchemaVersion);
}

RpcModel sidecar_from_json(const json& document, const std::string& source) {
  check_schema(document, source);
  RpcModel model = coefficients_from_json(required(document, "rpc", "", source), "rpc", source);
  model.sensor = optional_string(document, "sensor", source).value_or("");
  // The format the model was first read from survives the round trip through a sidecar.
  model.format =
      optional_string(document, "source_format", source).value_or(format_name::kDiastereoJson);
  model.image_size = sidecar_image_size(document, source);
  model.correction = sidecar_correction(document, source);
  model.crop_offset = sidecar_crop_offset(document, source);
  return model;
}

json polynomial_json(const Polynomial& p) {
  return json(std::vector<double>(p.begin(), p.end()));
}

}  // namespace

RpcModel rpc_from_json(const json& document, const std::string& source) {
  if (!document.is_object())
    throw_input_error(source, ": JSON document is ", document.type_name(),
                      "; expected an object with RPC coefficients");
  RpcModel model;
  if (document.contains("schema")) {
    model = sidecar_from_json(document, source);
  } else if (document.contains("rpc")) {
    model = coefficients_from_json(document["rpc"], "rpc", source);
    model.image_size = dfc_image_size(document, source);
    model.format = format_name::kRpcmJson;
  } else {
    model = coefficients_from_json(document, "", source);
    model.format = format_name::kRpcmJson;
  }
  return detail::validated(std::move(model), source);
}

json to_json(const RpcModel& model) {
  json rpc = json::object();
  for (const JsonScalar& f : kJsonScalars) rpc[f.key] = model.*f.member;
  for (const JsonPolynomial& f : kJsonPolynomials) rpc[f.key] = polynomial_json(model.*f.member);
  if (model.inverse)
    for (const JsonInversePolynomial& f : kJsonInversePolynomials)
      rpc[f.key] = polynomial_json((*model.inverse).*f.member);

  json document = {{"schema", kRpcJsonSchema},
                   {"schema_version", kRpcJsonSchemaVersion},
                   {"sensor", model.sensor},
                   {"source_format", model.format}};
  if (model.image_size) document["image_size"] = *model.image_size;
  if (model.crop_offset) document["crop_offset"] = *model.crop_offset;
  if (model.correction)
    document["correction"] = {{"dx_px", model.correction->dx_px},
                              {"dy_px", model.correction->dy_px},
                              {"reference", model.correction->reference}};
  document["rpc"] = std::move(rpc);
  return document;
}

RpcModel read_rpc_json(const std::filesystem::path& path) {
  const std::string source = path.string();
  const std::string content = detail::read_file(path);
  json document;
  try {
    document = json::parse(content);
  } catch (const json::exception& e) {
    throw_input_error(source, ": invalid JSON: ", e.what());
  }
  return rpc_from_json(document, source);
}

}  // namespace diastereo::rpc
