#include "diastereo/io/json_section.hpp"

namespace diastereo::io {

namespace fs = std::filesystem;
using nlohmann::json;

JsonSection::JsonSection(const json& doc, std::string pointer, const std::string& source)
    : doc_(doc), pointer_(std::move(pointer)), source_(source) {
  if (!doc_.is_object()) fail("", "an object");
}

bool JsonSection::has(const char* key) {
  known_.insert(key);
  return doc_.contains(key) && !doc_.at(key).is_null();
}

void JsonSection::path(const char* key, fs::path& value, const fs::path& base) {
  std::string text;
  get(key, text);
  if (!text.empty())
    value = (fs::path(text).is_absolute() ? fs::path(text) : base / text).lexically_normal();
}

const json& JsonSection::at(const char* key) {
  known_.insert(key);
  return doc_.at(key);
}

const json* JsonSection::find(const char* key) {
  known_.insert(key);
  return doc_.contains(key) ? &doc_.at(key) : nullptr;
}

JsonSection JsonSection::child(const char* key) {
  known_.insert(key);
  static const json empty = json::object();
  return JsonSection(doc_.contains(key) && !doc_.at(key).is_null() ? doc_.at(key) : empty,
                     pointer_ + "/" + key, source_);
}

void JsonSection::check_no_unknown_keys() const {
  for (const auto& [key, value] : doc_.items())
    if (!known_.count(key))
      throw_input_error(source_, ": unknown key ", pointer_, "/", key,
                        " (docs/config.md lists the keys)");
}

void JsonSection::fail(const std::string& key, const std::string& expected) const {
  throw_input_error(source_, ": ", pointer_, key.empty() ? "" : "/", key, " must be ", expected);
}

json optional_path_json(const fs::path& path) {
  return path.empty() ? json(nullptr) : json(path.string());
}

}  // namespace diastereo::io
