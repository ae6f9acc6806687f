// diastereo.json: parsing, validation, and reading it from a model file without loading the
// network (the archive is a zip; its extra files are plain records).
#include "diastereo/match/net/metadata.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diastereo/match/net/error.hpp"
#include "diastereo/match/net/torch_support.hpp"

namespace diastereo::net {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Reads one field with its type checked (nlohmann would turn 3.7 into 3 silently).
class FieldReader {
 public:
  FieldReader(const json& doc, const std::string& source) : doc_(doc), source_(source) {}

  bool has(const char* key) const { return doc_.contains(key) && !doc_.at(key).is_null(); }

  int integer(const char* key, int fallback) const {
    if (!has(key)) return fallback;
    const json& v = doc_.at(key);
    if (!v.is_number_integer()) fail(key, "must be an integer");
    return v.get<int>();
  }

  float number(const char* key, float fallback) const {
    if (!has(key)) return fallback;
    const json& v = doc_.at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "must be a finite number");
    return v.get<float>();
  }

  std::string text(const char* key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    const json& v = doc_.at(key);
    if (!v.is_string()) fail(key, "must be a string");
    return v.get<std::string>();
  }

  std::string required_text(const char* key) const {
    if (!has(key)) fail(key, "is required");
    const std::string value = text(key, "");
    if (value.empty()) fail(key, "must not be empty");
    return value;
  }

  template <class T>
  std::optional<std::array<T, 2>> pair(const char* key) const {
    if (!has(key)) return std::nullopt;
    const json& v = doc_.at(key);
    const bool ok = v.is_array() && v.size() == 2 &&
                    (std::is_integral_v<T> ? v[0].is_number_integer() && v[1].is_number_integer()
                                           : v[0].is_number() && v[1].is_number());
    if (!ok) fail(key, std::is_integral_v<T> ? "must be two integers" : "must be two numbers");
    return std::array<T, 2>{v[0].get<T>(), v[1].get<T>()};
  }

  [[noreturn]] void fail(const char* key, const std::string& what) const {
    throw_net_error(NetErrorKind::Input, source_, ": diastereo.json field \"", key, "\" ", what);
  }

 private:
  const json& doc_;
  const std::string& source_;
};

ModelRole parse_role(const FieldReader& reader, const std::string& output) {
  if (output == "keypoints") return ModelRole::Keypoints;
  if (output == "matches") return ModelRole::Matcher;
  if (output == "keypoints+matches") return ModelRole::Both;
  reader.fail("output", "must be \"keypoints\", \"matches\" or \"keypoints+matches\", not \"" +
                            output + "\"");
}

Antialias parse_antialias(const FieldReader& reader) {
  const std::string value = reader.text("antialias", "gaussian");
  if (value == "gaussian") return Antialias::Gaussian;
  if (value == "triangle") return Antialias::Triangle;
  if (value == "none") return Antialias::None;
  reader.fail("antialias", "must be \"gaussian\", \"triangle\" or \"none\", not \"" + value + "\"");
}

Padding parse_padding(const FieldReader& reader) {
  const std::string value = reader.text("padding", "zero");
  if (value == "zero") return Padding::Zero;
  if (value == "replicate") return Padding::Replicate;
  reader.fail("padding", "must be \"zero\" or \"replicate\", not \"" + value + "\"");
}

void read_identity(const FieldReader& reader, ModelMetadata& m) {
  m.version = reader.integer("version", 0);
  if (m.version != 1) {
    reader.fail("version",
                "must be 1 (the only version this build knows), not " + std::to_string(m.version));
  }
  m.architecture = reader.required_text("architecture");
  m.output = reader.required_text("output");
  m.role = parse_role(reader, m.output);
  m.device = reader.text("device", "any");
  if (m.device != "any" && m.device != "cpu" && m.device != "cuda") {
    reader.fail("device", "must be \"any\", \"cpu\" or \"cuda\", not \"" + m.device + "\"");
  }
}

void read_input(const FieldReader& reader, ModelMetadata& m) {
  m.channels = reader.integer("channels", m.channels);
  if (m.channels != 1 && m.channels != 3) reader.fail("channels", "must be 1 or 3");
  m.value_range = reader.pair<float>("value_range").value_or(m.value_range);
  if (m.value_range[0] == m.value_range[1]) reader.fail("value_range", "must not be empty");
  m.long_side = reader.integer("long_side", m.long_side);
  if (m.long_side < 0) reader.fail("long_side", "must be 0 (no resize) or positive");
  m.antialias = parse_antialias(reader);
  m.stride = reader.integer("stride", m.stride);
  if (m.stride < 1) reader.fail("stride", "must be positive");
  m.padding = parse_padding(reader);
  m.tile_size = reader.pair<int>("tile_size");
  if (m.tile_size && ((*m.tile_size)[0] <= 0 || (*m.tile_size)[1] <= 0 ||
                      (*m.tile_size)[0] % m.stride != 0 || (*m.tile_size)[1] % m.stride != 0)) {
    reader.fail("tile_size", "must be positive multiples of \"stride\"");
  }
}

void read_outputs(const FieldReader& reader, ModelMetadata& m) {
  m.max_keypoints = reader.integer("max_keypoints", m.max_keypoints);
  if (m.max_keypoints < 0) reader.fail("max_keypoints", "must be 0 (all) or positive");
  m.descriptor_dim = reader.integer("descriptor_dim", m.descriptor_dim);
  if (m.descriptor_dim < 0) reader.fail("descriptor_dim", "must be 0 (any) or positive");
  m.filter_threshold = reader.number("filter_threshold", m.filter_threshold);
  if (m.filter_threshold < 0) reader.fail("filter_threshold", "must not be negative");
}

std::string read_text_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw_net_error(NetErrorKind::Input, "cannot read ", path.string());
  return text.str();
}

bool is_package(const std::string& path) {
  return fs::path(path).extension() == ".pt2";
}

// The AOTInductor package X.pt2 keeps its metadata beside it as X.json, like any sidecar.
ModelMetadata read_package_metadata(const std::string& path) {
  const fs::path sidecar = fs::path(path).replace_extension(".json");
  if (!fs::is_regular_file(sidecar)) {
    throw_net_error(NetErrorKind::Input, path, ": an AOTInductor package needs its metadata in ",
                    sidecar.string(), " (the diastereo.json fields)");
  }
  return parse_metadata(read_text_file(sidecar), sidecar.string());
}

}  // namespace

ModelMetadata parse_metadata(const std::string& json_text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::exception& error) {
    throw_net_error(NetErrorKind::Input, source, ": diastereo.json is not valid JSON (",
                    error.what(), ")");
  }
  if (!doc.is_object()) {
    throw_net_error(NetErrorKind::Input, source, ": diastereo.json must be a JSON object");
  }
  const FieldReader reader(doc, source);
  ModelMetadata metadata;
  read_identity(reader, metadata);
  read_input(reader, metadata);
  read_outputs(reader, metadata);
  return metadata;
}

ModelMetadata read_metadata(const std::string& model_path) {
  if (!fs::exists(model_path)) {
    throw_net_error(NetErrorKind::Input, "model file not found: ", model_path);
  }
  if (!fs::is_regular_file(model_path)) {
    throw_net_error(NetErrorKind::Input, "model path is not a file: ", model_path);
  }
  if (is_package(model_path)) return read_package_metadata(model_path);
  const std::string text = read_archive_extra(model_path, "diastereo.json");
  if (text.empty()) {
    throw_net_error(NetErrorKind::Input, model_path,
                    " has no diastereo.json extra file, so nothing says what the model expects; "
                    "export it with scripts/export_lightglue.py (docs/learned-matching.md)");
  }
  return parse_metadata(text, model_path);
}

bool aoti_available() {
#if defined(DIASTEREO_WITH_AOTI)
  return true;
#else
  return false;
#endif
}

}  // namespace diastereo::net
