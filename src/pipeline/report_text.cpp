#include "report_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace diastereo::pipeline::report_detail {

using nlohmann::json;

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string base64(std::string_view bytes) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (unsigned char)bytes[i] << 16 | (unsigned char)bytes[i + 1] << 8 |
                       (unsigned char)bytes[i + 2];
    for (int shift : {18, 12, 6, 0}) out += kDigits[(v >> shift) & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest == 0) return out;
  unsigned v = (unsigned char)bytes[i] << 16;
  if (rest == 2) v |= (unsigned char)bytes[i + 1] << 8;
  out += kDigits[(v >> 18) & 63];
  out += kDigits[(v >> 12) & 63];
  out += rest == 2 ? kDigits[(v >> 6) & 63] : '=';
  out += '=';
  return out;
}

std::string format_number(double value) {
  if (!std::isfinite(value)) return std::isnan(value) ? "NaN" : value > 0 ? "inf" : "-inf";
  char buffer[64];
  // %.4g turns 12345.6 into 1.235e+04; whole figures that large read better written out.
  if (std::abs(value) >= 1e4 && std::abs(value) < 1e15)
    std::snprintf(buffer, sizeof buffer, "%.0f", value);
  else
    std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

std::string cell_text(const json& value) {
  if (value.is_null()) return "&ndash;";
  if (value.is_string()) return html_escape(value.get<std::string>());
  if (value.is_number_integer() || value.is_number_unsigned()) return value.dump();
  if (value.is_number()) return format_number(value.get<double>());
  if (value.is_boolean()) return value.get<bool>() ? "yes" : "no";
  if (value.is_array() && !value.empty() && value.size() <= 8 &&
      std::all_of(value.begin(), value.end(), [](const json& v) { return v.is_number(); })) {
    std::string text = "[";
    for (std::size_t k = 0; k < value.size(); ++k) text += (k ? ", " : "") + cell_text(value[k]);
    return text + "]";
  }
  return html_escape(value.dump());
}

std::string json_table(const json& rows, const std::string& empty) {
  if (!rows.is_array() || rows.empty()) return "<p class=\"none\">" + html_escape(empty) + "</p>\n";
  std::vector<std::string> keys;
  for (const json& row : rows)
    if (row.is_object())
      for (const auto& [key, value] : row.items())
        if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  // Wide tables (the surveys) scroll inside the page instead of running off its edge.
  std::string html = "<div class=\"scroll\"><table>\n<tr>";
  for (const std::string& key : keys) html += "<th>" + html_escape(key) + "</th>";
  html += "</tr>\n";
  for (const json& row : rows) {
    html += "<tr>";
    for (const std::string& key : keys)
      html += "<td>" + cell_text(row.is_object() ? row.value(key, json()) : json()) + "</td>";
    html += "</tr>\n";
  }
  return html + "</table></div>\n";
}

std::string key_value_table(const Rows& rows) {
  std::string html = "<table class=\"kv\">\n";
  for (const auto& [key, value] : rows)
    html += "<tr><th>" + html_escape(key) + "</th><td>" + cell_text(value) + "</td></tr>\n";
  return html + "</table>\n";
}

std::string key_value_table(const json& object) {
  Rows rows;
  for (const auto& [key, value] : object.items()) rows.emplace_back(key, value);
  return key_value_table(rows);
}

}  // namespace diastereo::pipeline::report_detail
