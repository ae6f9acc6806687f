#pragma once
// Sidecar JSON (docs/architecture.md §4): every primary output X.tif has X.json beside it, saying
// what it is (schema, schema_version), who made it (provenance), from what (inputs, with paths
// relative to the sidecar's folder) and how (params). Readers refuse what they do not know.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

namespace diastereo::io {

struct Provenance {
  std::string tool;          // e.g. "rpc-rectify"
  std::string tool_version;  // e.g. "0.1.0 (abc1234)"
  std::string command_line;
  std::string created_utc;  // ISO 8601; make_sidecar fills in now_utc_iso8601() when empty
};

// The current time as "YYYY-MM-DDTHH:MM:SSZ".
std::string now_utc_iso8601();

// {"schema": "diastereo.<kind>", "schema_version": 1, "tool", "tool_version", "command_line",
//  "created_utc", "inputs", "params"}; the caller adds the kind-specific fields.
nlohmann::json make_sidecar(const std::string& kind, const Provenance& provenance,
                            nlohmann::json inputs, nlohmann::json params);

// Pretty-printed, written atomically. Doubles are written in their shortest form that reads
// back bit-identical. NaN and infinities (which JSON cannot hold) are refused with Error(Runtime)
// naming their JSON pointer: store null or a string on purpose instead.
void write_sidecar(const std::filesystem::path& path, const nlohmann::json& sidecar);

// Reads and checks "schema" == "diastereo.<expected_kind>" and 1 <= "schema_version" <=
// max_supported_version. Error(Input) naming the file and the field otherwise (and for a missing
// file, or text that is not JSON, with the line and column of the problem).
nlohmann::json read_sidecar(const std::filesystem::path& path, const std::string& expected_kind,
                            int max_supported_version = 1);

// X.tif → X.json (X.ply → X.json). A primary that is itself JSON gets X.sidecar.json.
std::filesystem::path sidecar_path_for(const std::filesystem::path& primary);

// `file` as stored in the sidecar: relative to the sidecar's folder, with '/' separators, so the
// folder can move. Computed lexically on absolute paths (symbolic links are not resolved).
std::string path_for_sidecar(const std::filesystem::path& sidecar_path,
                             const std::filesystem::path& file);

// The path a sidecar stored, resolved against the sidecar's folder; absolute paths stay as is.
// Error(Input) naming the sidecar for an empty path.
std::filesystem::path resolve_from_sidecar(const std::filesystem::path& sidecar_path,
                                           const std::string& stored);

namespace detail {
[[noreturn]] void throw_missing_field(const std::filesystem::path& file,
                                      const std::string& json_pointer);
[[noreturn]] void throw_wrong_field_type(const std::filesystem::path& file,
                                         const std::string& json_pointer,
                                         const nlohmann::json& value, const std::string& expected);
[[noreturn]] void throw_unconvertible_field(const std::filesystem::path& file,
                                            const std::string& json_pointer,
                                            const nlohmann::json& value,
                                            const nlohmann::json::exception& error);
nlohmann::json::json_pointer parse_pointer(const std::string& json_pointer);

// True for a JSON integer (not 2.5, not "2") that T holds: nlohmann's own get<T> would
// truncate 2.5 to 2 and wrap -1 to 4294967295.
template <class T>
bool integer_fits(const nlohmann::json& value) {
  constexpr auto max = std::numeric_limits<T>::max();
  if (value.is_number_unsigned()) return value.get<std::uint64_t>() <= std::uint64_t{max};
  if (!value.is_number_integer()) return false;
  const std::int64_t number = value.get<std::int64_t>();
  if (number >= 0) return static_cast<std::uint64_t>(number) <= std::uint64_t{max};
  if constexpr (std::is_unsigned_v<T>) {
    return false;
  } else {
    return number >= std::int64_t{std::numeric_limits<T>::lowest()};
  }
}

// The field's value as T, checked strictly: an integer type takes only integers in its range,
// bool only true/false, a string only a string.
template <class T>
T convert_field(const nlohmann::json& value, const std::filesystem::path& file,
                const std::string& json_pointer) {
  if constexpr (std::is_same_v<T, nlohmann::json>) {
    return value;
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!value.is_boolean()) throw_wrong_field_type(file, json_pointer, value, "a boolean");
    return value.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!integer_fits<T>(value))
      throw_wrong_field_type(file, json_pointer, value,
                             "an integer from " +
                                 std::to_string(+std::numeric_limits<T>::lowest()) + " to " +
                                 std::to_string(+std::numeric_limits<T>::max()));
    return value.get<T>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!value.is_number()) throw_wrong_field_type(file, json_pointer, value, "a number");
    return value.get<T>();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!value.is_string()) throw_wrong_field_type(file, json_pointer, value, "a string");
    return value.get<std::string>();
  } else {
    try {
      return value.get<T>();
    } catch (const nlohmann::json::exception& error) {
      throw_unconvertible_field(file, json_pointer, value, error);
    }
  }
}
}  // namespace detail

// The field at `json_pointer` (e.g. "/params/tile_size/0") as T. Error(Input) naming `file` and
// the pointer when it is missing or of another type.
template <class T>
T sidecar_field(const nlohmann::json& doc, const std::string& json_pointer,
                const std::filesystem::path& file) {
  const nlohmann::json::json_pointer pointer = detail::parse_pointer(json_pointer);
  if (!doc.contains(pointer)) detail::throw_missing_field(file, json_pointer);
  return detail::convert_field<T>(doc.at(pointer), file, json_pointer);
}

// As sidecar_field, but a missing field (or null) gives `fallback`; a wrong type still throws.
template <class T>
T sidecar_field_or(const nlohmann::json& doc, const std::string& json_pointer,
                   const std::filesystem::path& file, T fallback) {
  const nlohmann::json::json_pointer pointer = detail::parse_pointer(json_pointer);
  if (!doc.contains(pointer) || doc.at(pointer).is_null()) return fallback;
  return detail::convert_field<T>(doc.at(pointer), file, json_pointer);
}

}  // namespace diastereo::io
