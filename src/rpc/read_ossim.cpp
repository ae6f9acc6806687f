// OSSIM keyword lists (.geom), the RPC files of OTB, CARS and shareloc (docs/rpc-info.md,
// "OSSIM .geom"): "key:  value" lines, sorted by key, the model's class in `type`. OSSIM writes
// the offsets in our own convention (0-based pixel centres: a Pléiades .geom says line_off
// 21109.5 where its DIMAP file says 21110.5), so they are taken as they are; the coefficients
// come in the RPC00B order (polynomial_format B) or in OSSIM's RPC00A order (A), which is
// reordered here.

#include <algorithm>
#include <array>
#include <map>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace detail {
namespace {

// The OSSIM classes that are RPC models (ossimRpcModel and the sensor classes built on it, which
// write the same keys); anything else (grids, physical models) is refused by name.
constexpr std::array<std::string_view, 7> kRpcTypes{
    "ossimRpcModel",   "ossimPleiadesModel",      "ossimQuickbirdRpcModel", "ossimIkonosRpcModel",
    "ossimSpot6Model", "ossimWorldView2RpcModel", "ossimNitfRpcModel"};

// Where term i of OSSIM's RPC00A polynomial sits in RPC00B's. OSSIM evaluates A as
// 1, L, P, H, LP, LH, PH, LPH, L², P², H², L³, L²P, L²H, LP², P³, P²H, LH², PH², H³ and B as
// 1, L, P, H, LP, LH, PH, L², P², H², LPH, L³, LP², LH², L²P, P³, PH², L²H, P²H, H³.
constexpr std::array<int, 20> kRpc00aToRpc00b{0, 1,  2,  3,  4,  5,  6,  10, 7,  8,
                                              9, 11, 14, 17, 12, 15, 18, 13, 16, 19};

std::string_view value_of(const Entries& keys, const std::string& key, const std::string& source) {
  const auto it = keys.find(key);
  if (it == keys.end()) throw_input_error(source, ": OSSIM keyword ", key, " is missing");
  return trim(it->second.value);
}

void require_rpc_type(const Entries& keys, const std::string& source) {
  const std::string type(value_of(keys, "type", source));
  if (std::find(kRpcTypes.begin(), kRpcTypes.end(), type) != kRpcTypes.end()) return;
  std::string known;
  for (std::string_view t : kRpcTypes) known += (known.empty() ? "" : ", ") + std::string(t);
  throw_input_error(source, ": OSSIM model type '", type, "' is not an RPC model; diastereo reads ",
                    known);
}

bool uses_rpc00a_order(const Entries& keys, const std::string& source) {
  if (!keys.contains("polynomial_format")) return false;  // OSSIM's default, B, when absent
  const std::string_view format = value_of(keys, "polynomial_format", source);
  if (format == "A") return true;
  if (format == "B") return false;
  throw_input_error(source, ": polynomial_format is '", format, "', expected A or B");
}

// line_num_coeff_00 … _19 (OSSIM's keys are the GDAL names in lower case).
Polynomial coefficients(const Entries& keys, std::string_view gdal_name, bool rpc00a,
                        const std::string& source) {
  Polynomial out{};
  const std::string stem = lowercase(gdal_name);
  for (int i = 0; i < 20; ++i) {
    const std::string key = stem + (i < 10 ? "_0" : "_") + std::to_string(i);
    out[rpc00a ? kRpc00aToRpc00b[i] : i] = parse_number(value_of(keys, key, source), source, key);
  }
  return out;
}

std::optional<std::array<int, 2>> image_size(const Entries& keys, const std::string& source) {
  if (!keys.contains("number_samples") || !keys.contains("number_lines")) return std::nullopt;
  return std::array<int, 2>{
      parse_positive_int(value_of(keys, "number_samples", source), source, "number_samples"),
      parse_positive_int(value_of(keys, "number_lines", source), source, "number_lines")};
}

}  // namespace

bool looks_like_ossim_keyword_list(std::string_view text) {
  // The model class is always written, as "type:  ossim…", anywhere in the sorted list.
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line = trim(text.substr(start, end - start));
    start = end + 1;
    if (line.rfind("type:", 0) == 0 && trim(line.substr(5)).rfind("ossim", 0) == 0) return true;
  }
  return false;
}

RpcModel ossim_from_string(std::string_view content, const std::string& source) {
  const Entries keys = text_entries(without_utf8_bom(content), source);
  require_rpc_type(keys, source);
  const bool rpc00a = uses_rpc00a_order(keys, source);
  RpcModel model;
  for (const ScalarField& f : kScalarFields) {
    const std::string key = lowercase(f.gdal);
    model.*f.member = parse_number(value_of(keys, key, source), source, key);
  }
  for (const PolynomialField& f : kPolynomialFields)
    model.*f.member = coefficients(keys, f.gdal, rpc00a, source);
  if (keys.contains("sensor")) model.sensor = std::string(value_of(keys, "sensor", source));
  model.image_size = image_size(keys, source);
  model.format = format_name::kOssimGeom;
  return validated(std::move(model), source);
}

}  // namespace detail

RpcModel read_ossim_geom(const std::filesystem::path& path) {
  return detail::ossim_from_string(detail::read_file(path), path.string());
}

}  // namespace diastereo::rpc
