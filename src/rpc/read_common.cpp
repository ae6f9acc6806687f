// Number parsing and file access shared by every RPC reader. Parsing is strict on purpose: a
// coefficient list cut short or a stray character is a corrupt camera, and a silently wrong
// camera costs a whole DSM, so nothing is skipped or guessed.

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc::detail {
namespace fs = std::filesystem;

namespace {

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f';
}

// Unit words vendors write after a value; their meaning is fixed by the field, so they are
// accepted and dropped.
bool is_unit_word(std::string_view word) {
  static constexpr std::array<std::string_view, 10> kUnits{
      "pixels", "pixel", "degrees", "degree", "deg", "meters", "meter", "metres", "metre", "m"};
  std::string lower(word);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return std::find(kUnits.begin(), kUnits.end(), lower) != kUnits.end();
}

std::vector<std::string_view> split_coefficients(std::string_view text) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  const auto is_separator = [](char c) { return is_blank(c) || c == ','; };
  while (i < text.size()) {
    while (i < text.size() && is_separator(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !is_separator(text[i])) ++i;
    if (i > start) tokens.push_back(text.substr(start, i - start));
  }
  return tokens;
}

}  // namespace

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

std::string_view without_utf8_bom(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  return text;
}

double parse_number(std::string_view text, const std::string& source, std::string_view field) {
  const std::string_view original = trim(text);
  if (original.empty())
    throw_input_error(source, ": RPC field ", field, " is empty; expected a number");
  std::string_view digits = original;
  // from_chars refuses a leading '+', which IKONOS files put on every value.
  if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+')
    digits.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::result_out_of_range)
    throw_input_error(source, ": RPC field ", field, " = '", original,
                      "' is out of the range of a double");
  if (ec != std::errc() || end != digits.data() + digits.size())
    throw_input_error(source, ": RPC field ", field, " = '", original, "' is not a number");
  if (!std::isfinite(value))
    throw_input_error(source, ": RPC field ", field, " = '", original, "' is not a finite number");
  return value;
}

double parse_quantity(std::string_view text, const std::string& source, std::string_view field) {
  const std::string_view value = trim(text);
  std::size_t split = 0;
  while (split < value.size() && !is_blank(value[split])) ++split;
  const std::string_view unit = trim(value.substr(split));
  if (!unit.empty() && !is_unit_word(unit))
    throw_input_error(source, ": RPC field ", field, " = '", value,
                      "': expected a number, optionally followed by a unit (pixels, degrees, "
                      "meters)");
  return parse_number(value.substr(0, split), source, field);
}

Polynomial parse_coefficients(std::string_view text, const std::string& source,
                              std::string_view field) {
  const std::vector<std::string_view> tokens = split_coefficients(text);
  if (tokens.size() != 20)
    throw_input_error(source, ": RPC field ", field, " has ", tokens.size(),
                      " coefficients; expected 20");
  Polynomial p{};
  for (std::size_t i = 0; i < p.size(); ++i)
    p[i] = parse_number(tokens[i], source, cat(field, "[", i + 1, "]"));
  return p;
}

int parse_positive_int(std::string_view text, const std::string& source, std::string_view field) {
  const std::string_view value = trim(text);
  int n = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
  if (ec != std::errc() || end != value.data() + value.size() || n <= 0)
    throw_input_error(source, ": field ", field, " = '", value, "' is not a positive integer");
  return n;
}

void require_readable_file(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw_input_error(path.string(), ": file not found");
  if (fs::is_directory(status))
    throw_input_error(path.string(), ": is a folder; expected an RPC file or an image");
}

std::string read_file(const fs::path& path) {
  require_readable_file(path);  // our message for folders: "expected an RPC file or an image"
  return io::read_file(path);
}

void require_single_model(std::optional<int> model_index, const std::string& source,
                          const char* format) {
  if (model_index && *model_index != 1)
    throw_usage_error(source, ": a ", format, " file holds one RPC model; model index ",
                      *model_index, " does not exist (give none, or 1)");
}

RpcModel validated(RpcModel model, const std::string& source) {
  validate(model, source);
  return model;
}

}  // namespace diastereo::rpc::detail
