#include "diastereo/io/sidecar.hpp"

#include <cmath>
#include <ctime>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSchemaPrefix = "diastereo.";
constexpr int kSchemaVersion = 1;

std::string schema_name(const std::string& kind) {
  return kSchemaPrefix + kind;
}

std::string abbreviated_dump(const json& value, std::size_t length = 60) {
  const std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  return text.size() <= length ? text : text.substr(0, length) + "...";
}

// JSON has no NaN or infinity: nlohmann would silently write null, and a reader would then see
// a missing value where the writer meant a number.
void reject_non_finite_numbers(const fs::path& path, const json& value,
                               const json::json_pointer& where) {
  if (value.is_number_float() && !std::isfinite(value.get<double>()))
    throw_runtime_error(path.string(), ": field ", where.to_string(), " is ", value.get<double>(),
                        ", which JSON cannot hold; store null instead");
  if (value.is_object())
    for (const auto& [key, item] : value.items())
      reject_non_finite_numbers(path, item, where / key);
  if (value.is_array())
    for (std::size_t i = 0; i < value.size(); ++i)
      reject_non_finite_numbers(path, value[i], where / i);
}

json inputs_or_params(const char* name, json value) {
  if (value.is_null()) return json::object();
  if (!value.is_object())
    throw_runtime_error("make_sidecar: ", name, " must be a JSON object, got ", value.type_name());
  return value;
}

// nlohmann's message minus its "[json.exception.parse_error.101] " tag. A parse error already
// says "parse error at line L, column C: ...".
std::string without_exception_tag(const std::string& what) {
  const std::size_t tag_end = what.find("] ");
  return tag_end == std::string::npos ? what : what.substr(tag_end + 2);
}

json parse_json_file(const fs::path& path) {
  const std::string text = read_file(path);
  try {
    return json::parse(text);
  } catch (const json::exception& error) {
    throw_input_error(path.string(), ": not valid JSON: ", without_exception_tag(error.what()));
  }
}

void check_schema(const fs::path& path, const json& doc, const std::string& expected_kind) {
  const std::string expected = schema_name(expected_kind);
  if (!doc.contains("schema"))
    throw_input_error(path.string(), ": field /schema is missing; expected \"", expected,
                      "\" (is this a diastereo sidecar?)");
  const json& schema = doc["schema"];
  if (!schema.is_string())
    detail::throw_wrong_field_type(path, "/schema", schema, "the string \"" + expected + "\"");
  if (schema.get<std::string>() != expected)
    throw_input_error(path.string(), ": field /schema is \"", schema.get<std::string>(),
                      "\", expected \"", expected, "\"");
}

void check_schema_version(const fs::path& path, const json& doc, const std::string& kind,
                          int max_supported_version) {
  const int version = sidecar_field<int>(doc, "/schema_version", path);
  if (version < 1 || version > max_supported_version)
    throw_input_error(path.string(), ": field /schema_version is ", version, ", this build reads ",
                      schema_name(kind), " versions 1 to ", max_supported_version,
                      version > max_supported_version ? " (written by a newer diastereo?)" : "");
}

}  // namespace

std::string now_utc_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

json make_sidecar(const std::string& kind, const Provenance& provenance, json inputs, json params) {
  if (kind.empty()) throw_runtime_error("make_sidecar: the sidecar kind is empty");
  json sidecar = json::object();
  sidecar["schema"] = schema_name(kind);
  sidecar["schema_version"] = kSchemaVersion;
  sidecar["tool"] = provenance.tool;
  sidecar["tool_version"] = provenance.tool_version;
  sidecar["command_line"] = provenance.command_line;
  sidecar["created_utc"] =
      provenance.created_utc.empty() ? now_utc_iso8601() : provenance.created_utc;
  sidecar["inputs"] = inputs_or_params("inputs", std::move(inputs));
  sidecar["params"] = inputs_or_params("params", std::move(params));
  return sidecar;
}

// nlohmann writes doubles with the shortest digits that parse back to the same bits (Grisu2
// with round-trip guarantee), so no precision setting is needed here.
void write_sidecar(const fs::path& path, const json& sidecar) {
  reject_non_finite_numbers(path, sidecar, json::json_pointer());
  std::string text;
  try {
    text = sidecar.dump(2) + "\n";
  } catch (const json::type_error& error) {  // e.g. a string that is not UTF-8
    throw_runtime_error(path.string(), ": cannot serialise the sidecar: ", error.what());
  }
  write_file_atomically(path, text);
}

json read_sidecar(const fs::path& path, const std::string& expected_kind,
                  int max_supported_version) {
  json doc = parse_json_file(path);
  if (!doc.is_object())
    throw_input_error(path.string(), ": expected a JSON object at the top level, found ",
                      doc.type_name());
  check_schema(path, doc, expected_kind);
  check_schema_version(path, doc, expected_kind, max_supported_version);
  return doc;
}

fs::path sidecar_path_for(const fs::path& primary) {
  if (primary.empty() || !primary.has_filename())
    throw_usage_error("no sidecar path for \"", primary.string(), "\": expected a file path");
  fs::path sidecar = primary;
  std::string extension = primary.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  // A JSON primary (e.g. matches.json) must not be overwritten by its own sidecar.
  sidecar.replace_extension(extension == ".json" ? ".sidecar.json" : ".json");
  return sidecar;
}

std::string path_for_sidecar(const fs::path& sidecar_path, const fs::path& file) {
  const fs::path folder = fs::absolute(sidecar_path).lexically_normal().parent_path();
  const fs::path target = fs::absolute(file).lexically_normal();
  const fs::path relative = target.lexically_relative(folder);
  // Empty when no relative path exists (different roots): keep the absolute one.
  return relative.empty() ? target.generic_string() : relative.generic_string();
}

fs::path resolve_from_sidecar(const fs::path& sidecar_path, const std::string& stored) {
  if (stored.empty()) throw_input_error(sidecar_path.string(), ": a stored path is empty");
  const fs::path path(stored);
  if (path.is_absolute()) return path;
  return (sidecar_path.parent_path() / path).lexically_normal();
}

namespace detail {

void throw_missing_field(const fs::path& file, const std::string& json_pointer) {
  throw_input_error(file.string(), ": field ", json_pointer, " is missing");
}

void throw_wrong_field_type(const fs::path& file, const std::string& json_pointer,
                            const json& value, const std::string& expected) {
  throw_input_error(file.string(), ": field ", json_pointer, " is ", value.type_name(), " ",
                    abbreviated_dump(value), ", expected ", expected);
}

void throw_unconvertible_field(const fs::path& file, const std::string& json_pointer,
                               const json& value, const json::exception& error) {
  throw_wrong_field_type(file, json_pointer, value,
                         "another shape (" + without_exception_tag(error.what()) + ")");
}

json::json_pointer parse_pointer(const std::string& json_pointer) {
  try {
    return json::json_pointer(json_pointer);
  } catch (const json::exception& error) {
    throw_runtime_error("invalid JSON pointer \"", json_pointer,
                        "\": ", without_exception_tag(error.what()));
  }
}

}  // namespace detail
}  // namespace diastereo::io
