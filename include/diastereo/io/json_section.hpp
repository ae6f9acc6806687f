#pragma once
// A strict reader of one JSON object of a configuration: every key must be known, every value
// of the right type, and a failure names the file, the key's JSON pointer and what was expected.
// The stages' option tables (io/options.hpp) read their keys through it, so that the pipeline
// config owns none of their options; see docs/config.md.

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <type_traits>

#include "diastereo/core/error.hpp"

namespace diastereo::io {

// True when `v` is a whole number within T's range (nlohmann's get<T> would wrap one beyond it
// into a wrong, valid-looking value).
template <class T>
bool integer_fits(const nlohmann::json& v) {
  if (!v.is_number_integer()) return false;
  return v.is_number_unsigned()
             ? v.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<T>::max())
             : v.get<std::int64_t>() >= std::int64_t(std::numeric_limits<T>::min()) &&
                   v.get<std::int64_t>() <= std::int64_t(std::numeric_limits<T>::max());
}

class JsonSection {
 public:
  // Error(Input) unless `doc` is an object. `pointer` is the section's place in the document
  // ("" for the top, "/matcher" ...), `source` the file for messages. Both must outlive this.
  JsonSection(const nlohmann::json& doc, std::string pointer, const std::string& source);

  // True when the key is present and not null; marks it as known either way.
  bool has(const char* key);
  // Reads the key into `value` when present, checking its JSON type against T's.
  template <class T>
  void get(const char* key, T& value);
  // A path; relative ones are taken against `base`. Absent or "": `value` is left as it is.
  void path(const char* key, std::filesystem::path& value, const std::filesystem::path& base);
  // A list of exactly N numbers.
  template <std::size_t N>
  void numbers(const char* key, std::optional<std::array<double, N>>& out);
  // A list of exactly N whole numbers that fit an int (a cast of 1e18 to int is undefined).
  template <std::size_t N>
  void integers(const char* key, std::optional<std::array<int, N>>& out);
  const nlohmann::json& at(const char* key);
  // The key's value, null included, or nullptr when absent; marks it as known.
  const nlohmann::json* find(const char* key);
  // The sub-object at `key` (an empty one when absent or null).
  JsonSection child(const char* key);

  // Fails unless `ok`, saying the key must be `expected`.
  void require(bool ok, const char* key, const std::string& expected) const {
    if (!ok) fail(key, expected);
  }
  // A name whose list a stage owns, checked by that stage's parser (which throws Error naming
  // the accepted values) and reported at this key.
  template <class Parse>
  void require_known_name(const char* key, const std::string& value, Parse parse) const;

  void check_no_unknown_keys() const;
  [[noreturn]] void fail(const std::string& key, const std::string& expected) const;
  const std::string& source() const { return source_; }
  const std::string& pointer() const { return pointer_; }

 private:
  const nlohmann::json& doc_;
  std::string pointer_;
  const std::string& source_;
  std::set<std::string> known_;
};

template <class T>
void JsonSection::get(const char* key, T& value) {
  if (!has(key)) return;
  const nlohmann::json& v = doc_.at(key);
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) fail(key, "true or false");
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) fail(key, "an integer");
    if (!integer_fits<T>(v))
      fail(key, "an integer from " + std::to_string(std::numeric_limits<T>::min()) + " to " +
                    std::to_string(std::numeric_limits<T>::max()));
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!v.is_number()) fail(key, "a number");
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!v.is_string()) fail(key, "a string");
  }
  try {
    value = v.get<T>();
  } catch (const nlohmann::json::exception&) {
    fail(key, "a value of another type");
  }
}

template <std::size_t N>
void JsonSection::numbers(const char* key, std::optional<std::array<double, N>>& out) {
  if (!has(key)) return;
  const nlohmann::json& v = doc_.at(key);
  const std::string expected = "a list of " + std::to_string(N) + " numbers";
  if (!v.is_array() || v.size() != N) fail(key, expected);
  std::array<double, N> a{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!v[i].is_number()) fail(key, expected);
    a[i] = v[i].get<double>();
  }
  out = a;
}

// v as an int when it is a whole number within int's range.
inline std::optional<int> exact_int(double v) {
  if (!(v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max()) ||
      v != std::floor(v))
    return std::nullopt;
  return static_cast<int>(v);
}

template <std::size_t N>
void JsonSection::integers(const char* key, std::optional<std::array<int, N>>& out) {
  std::optional<std::array<double, N>> values;
  numbers(key, values);
  if (!values) return;
  std::array<int, N> a{};
  for (std::size_t i = 0; i < N; ++i) {
    const std::optional<int> v = exact_int((*values)[i]);
    if (!v) fail(key, "a list of " + std::to_string(N) + " integers");
    a[i] = *v;
  }
  out = a;
}

template <class Parse>
void JsonSection::require_known_name(const char* key, const std::string& value, Parse parse) const {
  try {
    parse(value);
  } catch (const Error& e) {
    fail(key, std::string("a name its stage knows (") + e.what() + ")");
  }
}

// "null" for an empty path: what a resolved config writes for an unset optional file.
nlohmann::json optional_path_json(const std::filesystem::path& path);

}  // namespace diastereo::io
