// The two plain-text RPC layouts: "KEY: value" lines (_RPC.TXT, IKONOS, Planet, SkySat) and
// DigitalGlobe's .RPB statements ("key = value;").

#include <algorithm>
#include <cctype>
#include <map>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace detail {

std::string lowercase(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

namespace {

void add_entry(Entries& entries, std::string key, std::string_view value, int line,
               const std::string& source) {
  const auto [it, inserted] = entries.try_emplace(key, Entry{std::string(value), line});
  if (!inserted)
    throw_input_error(source, ": RPC field ", key, " appears twice (lines ", it->second.line,
                      " and ", line, ")");
}

}  // namespace

// ---------------------------------------------------------------- "KEY: value" text

Entries text_entries(std::string_view content, const std::string& source) {
  Entries entries;
  int line_number = 0;
  std::size_t start = 0;
  while (start <= content.size()) {
    const std::size_t end = std::min(content.find('\n', start), content.size());
    const std::string_view line = trim(content.substr(start, end - start));
    ++line_number;
    start = end + 1;
    if (line.empty()) continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos)
      throw_input_error(source, ":", line_number, ": '", line.substr(0, 60),
                        "' is not 'KEY: value'");
    add_entry(entries, std::string(trim(line.substr(0, colon))), line.substr(colon + 1),
              line_number, source);
  }
  return entries;
}

namespace {

// `name` is the key as the format spells it, for the message; `key` is how it is stored.
const Entry& required(const Entries& entries, const std::string& key, const std::string& source,
                      std::string_view name = {}) {
  const auto it = entries.find(key);
  if (it == entries.end())
    throw_input_error(source, ": RPC field ", name.empty() ? key : name, " is missing");
  return it->second;
}

// "file:line", so an error points at the line like a compiler's does.
std::string at_line(const std::string& source, const Entry& entry) {
  return cat(source, ":", entry.line);
}

// Vendors write the 20 coefficients either one per line (LINE_NUM_COEFF_1 .. _20) or, as
// GDAL's metadata does, as one line of 20.
Polynomial text_polynomial(const Entries& entries, const std::string& key,
                           const std::string& source) {
  const auto whole = entries.find(key);
  const bool has_numbered = entries.count(key + "_1") > 0;
  if (whole != entries.end() && has_numbered)
    throw_input_error(source, ": RPC field ", key, " is given both as one line (line ",
                      whole->second.line, ") and as ", key, "_1..20");
  if (whole != entries.end())
    return parse_coefficients(whole->second.value, at_line(source, whole->second), key);
  Polynomial p{};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::string numbered = cat(key, "_", i + 1);
    const Entry& entry = required(entries, numbered, source);
    p[i] = parse_number(entry.value, at_line(source, entry), numbered);
  }
  if (entries.count(key + "_21"))
    throw_input_error(source, ": RPC field ", key, "_21 exists; expected 20 coefficients");
  return p;
}

// ---------------------------------------------------------------- RPB statements

bool is_identifier_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

class RpbScanner {
 public:
  RpbScanner(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  // Keys are stored lower-case: GDAL writes "SpecId" where DigitalGlobe writes "specId".
  Entries statements() {
    Entries entries;
    for (skip_blanks(); pos_ < text_.size(); skip_blanks()) {
      const int line = line_;
      const std::string key = identifier();
      skip_blanks();
      if (pos_ >= text_.size() || peek() == ';') {  // "END;"
        if (pos_ < text_.size()) ++pos_;
        continue;
      }
      if (peek() != '=') fail(cat("expected '=' after '", key, "'"));
      ++pos_;
      skip_blanks();
      const std::string_view value = this->value();
      if (key != "BEGIN_GROUP" && key != "END_GROUP")
        add_entry(entries, lowercase(key), value, line, source_);
    }
    return entries;
  }

 private:
  char peek() const { return text_[pos_]; }

  void skip_blanks() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(peek()))) {
      if (peek() == '\n') ++line_;
      ++pos_;
    }
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw_input_error(source_, ":", line_, ": RPB syntax: ", what);
  }

  std::string identifier() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && is_identifier_char(peek())) ++pos_;
    if (pos_ == start) fail(cat("unexpected character '", peek(), "'; expected a key"));
    return std::string(text_.substr(start, pos_ - start));
  }

  // A parenthesised list, a quoted string, or a bare word up to ';' or the end of the line.
  std::string_view value() {
    if (pos_ < text_.size() && (peek() == '(' || peek() == '"')) {
      const char close = peek() == '(' ? ')' : '"';
      const std::size_t start = ++pos_;
      const std::size_t end = text_.find(close, start);
      // A ';' or '=' inside means the list ran into the next statement.
      if (end == std::string_view::npos ||
          (close == ')' &&
           text_.substr(start, end - start).find_first_of(";=") != std::string_view::npos))
        fail(cat("missing closing '", close, "'"));
      line_ += static_cast<int>(std::count(text_.begin() + start, text_.begin() + end, '\n'));
      pos_ = end + 1;
      skip_spaces_on_line();
      if (pos_ < text_.size() && peek() == ';') ++pos_;
      return text_.substr(start, end - start);
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size() && peek() != ';' && peek() != '\n') ++pos_;
    const std::string_view word = trim(text_.substr(start, pos_ - start));
    if (pos_ < text_.size() && peek() == ';') ++pos_;
    return word;
  }

  void skip_spaces_on_line() {
    while (pos_ < text_.size() && (peek() == ' ' || peek() == '\t' || peek() == '\r')) ++pos_;
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

}  // namespace

RpcModel rpc_text_from_string(std::string_view content, const std::string& source) {
  const Entries entries = text_entries(without_utf8_bom(content), source);
  RpcModel model;
  for (const ScalarField& f : kScalarFields) {
    const Entry& entry = required(entries, f.gdal, source);
    model.*f.member = parse_quantity(entry.value, at_line(source, entry), f.gdal);
  }
  for (const PolynomialField& f : kPolynomialFields)
    model.*f.member = text_polynomial(entries, f.gdal, source);
  model.format = format_name::kRpcText;
  return validated(std::move(model), source);
}

RpcModel rpb_from_string(std::string_view content, const std::string& source) {
  const Entries entries = RpbScanner(without_utf8_bom(content), source).statements();
  RpcModel model;
  for (const ScalarField& f : kScalarFields) {
    const Entry& entry = required(entries, lowercase(f.rpb), source, f.rpb);
    model.*f.member = parse_number(entry.value, at_line(source, entry), f.rpb);
  }
  for (const PolynomialField& f : kPolynomialFields) {
    const Entry& entry = required(entries, lowercase(f.rpb), source, f.rpb);
    model.*f.member = parse_coefficients(entry.value, at_line(source, entry), f.rpb);
  }
  if (const auto it = entries.find("satid"); it != entries.end())
    model.sensor = std::string(trim(it->second.value));
  model.format = format_name::kRpb;
  return validated(std::move(model), source);
}

}  // namespace detail

RpcModel read_rpc_text(const std::filesystem::path& path) {
  return detail::rpc_text_from_string(detail::read_file(path), path.string());
}

RpcModel read_rpb(const std::filesystem::path& path) {
  return detail::rpb_from_string(detail::read_file(path), path.string());
}

}  // namespace diastereo::rpc
