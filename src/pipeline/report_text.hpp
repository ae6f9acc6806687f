#pragma once
// The text helpers of the run report (report.html): escaping for HTML, base64 for the inline
// quicklook, numbers as a person reads them, and any JSON value as a table cell. Internal to
// src/pipeline/report_*.cpp.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace diastereo::pipeline::report_detail {

// `&`, `<`, `>`, `"` and `'` as entities: safe in element text and in quoted attributes.
std::string html_escape(std::string_view text);

// RFC 4648 base64 with padding, for a data: URI.
std::string base64(std::string_view bytes);

// 4 significant digits (no exponent below 1e6): "0.1235", "-40.12", "12346".
std::string format_number(double value);

// A JSON value as escaped cell text: strings as they are, numbers by format_number, null as
// "–", arrays and objects compactly.
std::string cell_text(const nlohmann::json& value);

// An array of objects as an HTML table, one column per key present (in order of first
// appearance); `empty` as a paragraph when there is no row.
std::string json_table(const nlohmann::json& rows, const std::string& empty);

// One object's keys and values as a two-column table (in the object's order: by key).
std::string key_value_table(const nlohmann::json& object);
// The rows in the order given.
using Rows = std::vector<std::pair<std::string, nlohmann::json>>;
std::string key_value_table(const Rows& rows);

}  // namespace diastereo::pipeline::report_detail
