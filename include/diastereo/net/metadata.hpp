#pragma once
// diastereo.json, the metadata every exported network carries (docs/learned-matching.md,
// docs/monster-infer.md): where it is read from, and the typed field reader both runners parse
// it with. Each runner owns what its fields mean (match_net/metadata.hpp,
// stereo_net/metadata.hpp); this is only the reading. nlohmann_json is used header-only, so
// this header is for runner sources, not for their public headers.

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "diastereo/net/error.hpp"

namespace diastereo::net {

struct MetadataText {
  std::string text;    // the JSON
  std::string source;  // where it came from, for messages: the model file, or X.json
};

// The diastereo.json of `model_path`: the TorchScript archive's extra file, or for an
// AOTInductor package X.pt2 the X.json beside it. NetError(Input) when the file is missing, not
// a file, not an archive, or carries no metadata; `export_hint` says how to make one
// ("export it with scripts/export_monster.py (docs/monster.md)").
MetadataText read_metadata_text(const std::string& model_path, const std::string& export_hint);

// The parsed document; NetError(Input) for invalid JSON or anything but an object.
nlohmann::json parse_metadata_document(const std::string& text, const std::string& source);

// Reads one field with its type checked (nlohmann would turn 3.7 into 3 silently); every
// failure is a NetError(Input) naming the source and the field.
class MetadataFields {
 public:
  MetadataFields(const nlohmann::json& doc, const std::string& source)
      : doc_(doc), source_(source) {}

  bool has(const char* key) const { return doc_.contains(key) && !doc_.at(key).is_null(); }

  int integer(const char* key, int fallback) const {
    if (!has(key)) return fallback;
    const nlohmann::json& v = doc_.at(key);
    if (!v.is_number_integer()) fail(key, "must be an integer");
    return v.get<int>();
  }

  int integer(const char* key, int fallback, int minimum) const {
    if (!has(key)) return fallback;
    const nlohmann::json& v = doc_.at(key);
    if (!v.is_number_integer() || v.get<long long>() < minimum)
      fail(key, "must be an integer of at least " + std::to_string(minimum));
    return v.get<int>();
  }

  float number(const char* key, float fallback) const {
    if (!has(key)) return fallback;
    const nlohmann::json& v = doc_.at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "must be a finite number");
    return v.get<float>();
  }

  std::string text(const char* key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    const nlohmann::json& v = doc_.at(key);
    if (!v.is_string()) fail(key, "must be a string");
    return v.get<std::string>();
  }

  std::string nonempty_text(const char* key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    const nlohmann::json& v = doc_.at(key);
    if (!v.is_string() || v.get<std::string>().empty()) fail(key, "must be a non-empty string");
    return v.get<std::string>();
  }

  std::string required_text(const char* key) const {
    if (!has(key)) fail(key, "is required");
    const std::string value = text(key, "");
    if (value.empty()) fail(key, "must not be empty");
    return value;
  }

  std::string one_of(const char* key, const std::string& fallback,
                     const std::vector<std::string>& allowed) const {
    const std::string value = nonempty_text(key, fallback);
    for (const std::string& a : allowed)
      if (a == value) return value;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    fail(key, "must be one of " + list + ", not \"" + value + "\"");
  }

  // Two numbers (two integers for an integral T).
  template <class T>
  std::optional<std::array<T, 2>> pair(const char* key) const {
    if (!has(key)) return std::nullopt;
    const nlohmann::json& v = doc_.at(key);
    const bool ok = v.is_array() && v.size() == 2 &&
                    (std::is_integral_v<T> ? v[0].is_number_integer() && v[1].is_number_integer()
                                           : v[0].is_number() && v[1].is_number());
    if (!ok) fail(key, std::is_integral_v<T> ? "must be two integers" : "must be two numbers");
    return std::array<T, 2>{v[0].get<T>(), v[1].get<T>()};
  }

  // Two increasing numbers [low, high].
  std::array<float, 2> range(const char* key, std::array<float, 2> fallback) const {
    if (!has(key)) return fallback;
    const nlohmann::json& v = doc_.at(key);
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number() ||
        !(v[0].get<double>() < v[1].get<double>()))
      fail(key, "must be two increasing numbers [low, high]");
    return {v[0].get<float>(), v[1].get<float>()};
  }

  const nlohmann::json& at(const char* key) const { return doc_.at(key); }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw_net_error(NetErrorKind::Input, source_, ": diastereo.json field \"", key, "\" ", what);
  }

 private:
  const nlohmann::json& doc_;
  const std::string& source_;
};

}  // namespace diastereo::net
