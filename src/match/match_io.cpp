#include "diastereo/match/match_io.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"

namespace diastereo::match {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kKind = "matches";
constexpr const char* kCsvHeader = "x_left,y_left,x_right,y_right,score";
constexpr std::array<const char*, 5> kColumns = {"x_left", "y_left", "x_right", "y_right", "score"};

std::array<double, 5> values_of(const Match& m) {
  return {m.left.x, m.left.y, m.right.x, m.right.y, m.score};
}

void require_finite(const MatchSet& set, const fs::path& path) {
  for (std::size_t i = 0; i < set.matches.size(); ++i)
    for (std::size_t c = 0; c < kColumns.size(); ++c)
      if (!std::isfinite(values_of(set.matches[i])[c]))
        throw_runtime_error(path.string(), ": match ", i, " has a non-finite ", kColumns[c],
                            "; match files hold finite numbers only");
}

json stored_path(const fs::path& file, const fs::path& image) {
  return image.empty() ? json() : json(io::path_for_sidecar(file, image));
}

// Everything of the file but the match list: the sidecar of docs/architecture.md §4.
json header(const fs::path& file, const MatchSet& set, const MatchFileInfo& info) {
  const json inputs = {{"left", stored_path(file, set.left)},
                       {"right", stored_path(file, set.right)}};
  json doc = io::make_sidecar(kKind, info.provenance, inputs, info.params);
  doc["left"] = inputs["left"];
  doc["right"] = inputs["right"];
  doc["method"] = set.method;
  doc["stats"] = info.stats;
  doc["count"] = set.matches.size();
  return doc;
}

std::string shortest(double value) {
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), end);
}

// The header pretty-printed, then one match per line: a diff or a reader's eye can follow a
// match list of thousands, which one number per line would not allow.
std::string json_text(const json& head, const Matches& matches) {
  std::string text = head.dump(2);
  text.erase(text.find_last_of('}'));
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  text += ",\n  \"matches\": [";
  for (std::size_t i = 0; i < matches.size(); ++i) {
    text += i ? ",\n    " : "\n    ";
    json row = json::array();
    for (double v : values_of(matches[i])) row.push_back(v);
    text += row.dump();
  }
  text += matches.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return text;
}

std::string csv_text(const Matches& matches) {
  std::string text = std::string(kCsvHeader) + "\n";
  for (const Match& m : matches) {
    const std::array<double, 5> v = values_of(m);
    for (std::size_t c = 0; c < v.size(); ++c) text += (c ? "," : "") + shortest(v[c]);
    text += '\n';
  }
  return text;
}

Match match_from(const std::array<double, 5>& v) {
  return {{v[0], v[1]}, {v[2], v[3]}, v[4]};
}

fs::path image_path(const json& doc, const std::string& pointer, const fs::path& file) {
  const std::string stored = io::sidecar_field_or<std::string>(doc, pointer, file, "");
  return stored.empty() ? fs::path() : io::resolve_from_sidecar(file, stored);
}

void read_description(const json& doc, const fs::path& file, MatchSet& set) {
  set.left = image_path(doc, "/left", file);
  set.right = image_path(doc, "/right", file);
  set.method = io::sidecar_field_or<std::string>(doc, "/method", file, "");
}

Matches matches_from_json(const json& doc, const fs::path& file) {
  const json list = io::sidecar_field<json>(doc, "/matches", file);
  if (!list.is_array())
    throw_input_error(file.string(), ": field /matches must be an array of [x_left, y_left, ",
                      "x_right, y_right, score] rows, got ", list.type_name());
  Matches out;
  out.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = cat("/matches/", i);
    if (!list[i].is_array() || list[i].size() != kColumns.size())
      throw_input_error(file.string(), ": field ", where,
                        " must be an array of 5 numbers [x_left, y_left, x_right, y_right, "
                        "score], got ",
                        list[i].dump());
    std::array<double, 5> v{};
    for (std::size_t c = 0; c < v.size(); ++c) {
      const json& value = list[i][c];
      if (!value.is_number() || !std::isfinite(value.get<double>()))
        throw_input_error(file.string(), ": field ", where, "/", c, " (", kColumns[c],
                          ") must be a finite number, got ", value.dump());
      v[c] = value.get<double>();
    }
    out.push_back(match_from(v));
  }
  return out;
}

std::string trimmed(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(trimmed(std::string_view(line).substr(start, comma - start)));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

double csv_number(const std::string& field, const fs::path& file, std::size_t line,
                  std::size_t column) {
  double value = 0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  if (field.empty() || ec != std::errc() || ptr != end || !std::isfinite(value))
    throw_input_error(file.string(), ":", line, ": column ", kColumns[column], " = '", field,
                      "' is not a finite number");
  return value;
}

Matches matches_from_csv(const std::string& text, const fs::path& file) {
  std::istringstream in(text);
  std::string line;
  std::size_t number = 0;
  Matches out;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trimmed(line).empty()) continue;
    const std::vector<std::string> fields = split_commas(line);
    if (!header_seen) {
      std::string joined;
      for (std::size_t c = 0; c < fields.size(); ++c) joined += (c ? "," : "") + fields[c];
      if (joined != kCsvHeader)
        throw_input_error(file.string(), ":", number, ": expected the header '", kCsvHeader,
                          "', got '", line, "'");
      header_seen = true;
      continue;
    }
    if (fields.size() != kColumns.size())
      throw_input_error(file.string(), ":", number, ": expected 5 comma-separated numbers (",
                        kCsvHeader, "), got ", fields.size(), " fields");
    std::array<double, 5> v{};
    for (std::size_t c = 0; c < v.size(); ++c) v[c] = csv_number(fields[c], file, number, c);
    out.push_back(match_from(v));
  }
  if (!header_seen)
    throw_input_error(file.string(), ": empty match file (expected the header '", kCsvHeader, "')");
  return out;
}

// A stored count that disagrees with the list means a truncated or hand-edited file.
void check_count(const json& doc, const fs::path& doc_file, const fs::path& data_file,
                 std::size_t found) {
  const auto count = io::sidecar_field_or<std::size_t>(doc, "/count", doc_file, found);
  if (count != found)
    throw_input_error(data_file.string(), ": holds ", found, " matches but ", doc_file.string(),
                      " says /count = ", count, " (truncated or edited file?)");
}

}  // namespace

MatchFormat match_format_for(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension == ".csv" ? MatchFormat::Csv : MatchFormat::Json;
}

void write_matches(const fs::path& path, const MatchSet& set, const MatchFileInfo& info) {
  require_finite(set, path);
  if (match_format_for(path) == MatchFormat::Json) {
    io::write_file_atomically(path, json_text(header(path, set, info), set.matches));
    return;
  }
  const fs::path sidecar = io::sidecar_path_for(path);
  json doc = header(sidecar, set, info);
  doc["matches_file"] = io::path_for_sidecar(sidecar, path);
  io::write_file_atomically(path, csv_text(set.matches));
  io::write_sidecar(sidecar, doc);
}

MatchSet read_matches(const fs::path& path) {
  MatchSet set;
  if (match_format_for(path) == MatchFormat::Json) {
    const json doc = io::read_sidecar(path, kKind);
    read_description(doc, path, set);
    set.matches = matches_from_json(doc, path);
    check_count(doc, path, path, set.matches.size());
    return set;
  }
  set.matches = matches_from_csv(io::read_file(path), path);
  const fs::path sidecar = io::sidecar_path_for(path);
  if (fs::exists(sidecar)) {
    const json doc = io::read_sidecar(sidecar, kKind);
    read_description(doc, sidecar, set);
    check_count(doc, sidecar, path, set.matches.size());
  }
  return set;
}

}  // namespace diastereo::match
