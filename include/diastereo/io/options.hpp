#pragma once
// One declaration per option (docs/architecture.md, "Options"). A stage declares each of its
// options once, in a table: the JSON key (the one spelling; the command-line flag is derived from
// it), its type, help line, unit, the check of its value and what a rejected value must be. The
// default is the value of the stage's own options struct. From the table come the tool's flags
// (cli/options.hpp), the config's reader and writer, the sidecar's `params` and the check of the
// values whoever set them, so that an option is added with one row (PDAL's Stage::addArgs and
// COLMAP's OptionManager are the models).

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/core/names.hpp"
#include "diastereo/io/json_section.hpp"

namespace diastereo::io {

enum class OptionType {
  Bool,       // true / false; on the command line --key and --no-key
  MaybeBool,  // true / false / null (the stage decides); on the command line on, off or auto
  Integer,    // a whole number that fits an int
  Number,     // any finite number
  Text,       // a string
  Name,       // one of `names`
  Path,       // a file name; in a config relative to the config's folder; null or "" for none
  Integers,   // a list of `count` whole numbers
  Numbers,    // a list of `count` numbers
  Texts,      // a list of strings; on the command line the flag is repeated
};

struct OptionSpec {
  std::string key{};  // the JSON key, e.g. "left_right_tau"; the flag is --left-right-tau
  OptionType type = OptionType::Number;
  std::string help{};                // one line for --help and docs
  std::string unit{};                // "px", "m", "MiB" ... ("" for none), said in --help
  std::string expected{};            // what an accepted value is ("positive", "2 to 4")
  std::vector<std::string> names{};  // Name: the accepted names (a NameTable's)
  int count = 0;                     // Integers / Numbers: how many values
  bool nullable = false;        // null is a value of its own (and no value on the command line)
  bool in_config = true;        // a key of the stage's config section
  bool on_command_line = true;  // a flag of the stage's tool
  // Older command-line spellings still accepted ("--lr-tau"; "!--no-lr-check" negates a Bool).
  std::vector<std::string> former_flags{};

  std::string flag() const;  // "--" + key with '-' for '_'
};

// "" when `value` has the row's type (and names, count); else what it must be.
std::string type_mismatch(const OptionSpec& spec, const nlohmann::json& value);

// The common checks of a number, each with what an accepted value is: a row's check and its
// message come from one expression (`io::at_least(0)`: ">= 0").
struct NumberCheck {
  std::function<bool(double)> ok;
  std::string expected;
};
NumberCheck at_least(double low);              // ">= low"
NumberCheck positive();                        // "positive" (and finite)
NumberCheck from_to(double low, double high);  // "from low to high"

template <class O>
struct OptionRow {
  OptionSpec spec;
  std::function<nlohmann::json(const O&)> get;         // the current value
  std::function<void(O&, const nlohmann::json&)> set;  // from a value of the row's type
  std::function<bool(const O&)> valid = [](const O&) { return true; };  // the value's check
};

namespace options_detail {

template <class T>
constexpr OptionType type_of() {
  if constexpr (std::is_same_v<T, bool>) return OptionType::Bool;
  if constexpr (std::is_same_v<T, std::optional<bool>>) return OptionType::MaybeBool;
  if constexpr (std::is_same_v<T, int> || std::is_same_v<T, std::int64_t>)
    return OptionType::Integer;
  if constexpr (std::is_same_v<T, double>) return OptionType::Number;
  if constexpr (std::is_same_v<T, std::string>) return OptionType::Text;
  if constexpr (std::is_same_v<T, std::filesystem::path>) return OptionType::Path;
  if constexpr (std::is_same_v<T, std::vector<std::string>>) return OptionType::Texts;
  static_assert(std::is_same_v<T, bool> || std::is_same_v<T, std::optional<bool>> ||
                    std::is_same_v<T, int> || std::is_same_v<T, std::int64_t> ||
                    std::is_same_v<T, double> || std::is_same_v<T, std::string> ||
                    std::is_same_v<T, std::filesystem::path> ||
                    std::is_same_v<T, std::vector<std::string>>,
                "a field of another type is a custom row");
  return OptionType::Number;
}

template <class T>
nlohmann::json to_json(const T& value) {
  if constexpr (std::is_same_v<T, std::optional<bool>>)
    return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
  else if constexpr (std::is_same_v<T, std::filesystem::path>)
    return value.empty() ? nlohmann::json(nullptr) : nlohmann::json(value.string());
  else
    return nlohmann::json(value);
}

template <class T>
T from_json(const nlohmann::json& value) {
  if constexpr (std::is_same_v<T, std::optional<bool>>)
    return value.is_null() ? std::nullopt : std::optional<bool>(value.get<bool>());
  else if constexpr (std::is_same_v<T, std::filesystem::path>)
    return value.is_null() ? std::filesystem::path()
                           : std::filesystem::path(value.get<std::string>());
  else
    return value.get<T>();
}

}  // namespace options_detail

template <class O>
class OptionTable {
 public:
  // A row bound to the field `access` returns: a lambda `[](auto& o) -> auto& { return o.x; }`
  // serving both the const and the mutable struct. `valid` checks the field's value.
  template <class Access, class Valid>
  OptionTable& field(OptionSpec spec, Access access, Valid valid) {
    using T = std::remove_cvref_t<decltype(access(std::declval<O&>()))>;
    spec.type = options_detail::type_of<T>();
    // A string field with names is a Name (a NameTable's names, kept as text by the stage).
    if (spec.type == OptionType::Text && !spec.names.empty()) {
      spec.type = OptionType::Name;
      if (spec.expected.empty()) spec.expected = or_list(spec.names);
    }
    if constexpr (std::is_same_v<T, std::string>)
      if (!spec.names.empty()) return add_named_text(std::move(spec), access, valid);
    if constexpr (std::is_same_v<T, std::optional<bool>>) spec.nullable = true;
    OptionRow<O> row{
        std::move(spec), [access](const O& o) { return options_detail::to_json<T>(access(o)); },
        [access](O& o, const nlohmann::json& v) { access(o) = options_detail::from_json<T>(v); },
        [access, valid](const O& o) { return valid(access(o)); }};
    rows_.push_back(std::move(row));
    return *this;
  }
  // A numeric field with one of the common checks; its `expected` unless the spec says it.
  template <class Access>
  OptionTable& field(OptionSpec spec, Access access, const NumberCheck& check) {
    if (spec.expected.empty()) spec.expected = check.expected;
    return field(std::move(spec), access,
                 [ok = check.ok](const auto& v) { return ok(static_cast<double>(v)); });
  }
  template <class Access>
  OptionTable& field(OptionSpec spec, Access access) {
    return field(std::move(spec), access, [](const auto&) { return true; });
  }
  // A string field whose value must be one of spec.names (kept as text by the stage).
  template <class Access, class Valid>
  OptionTable& add_named_text(OptionSpec spec, Access access, Valid valid) {
    std::vector<std::string> names = spec.names;
    rows_.push_back({std::move(spec), [access](const O& o) { return nlohmann::json(access(o)); },
                     [access](O& o, const nlohmann::json& v) { access(o) = v.get<std::string>(); },
                     [access, valid, names](const O& o) {
                       return std::find(names.begin(), names.end(), access(o)) != names.end() &&
                              valid(access(o));
                     }});
    return *this;
  }
  // An enum field, through its name table.
  template <class E, class Access>
  OptionTable& name(OptionSpec spec, Access access, const NameTable<E>& names) {
    spec.type = OptionType::Name;
    spec.names = names.names();
    rows_.push_back({std::move(spec),
                     [access, &names](const O& o) { return nlohmann::json(names.name(access(o))); },
                     [access, &names](O& o, const nlohmann::json& v) {
                       access(o) = names.parse(v.get<std::string>());
                     }});
    return *this;
  }
  // A row with its own conversion: a value that is no single field ([w, h], [radius, count]).
  OptionTable& custom(
      OptionSpec spec, std::function<nlohmann::json(const O&)> get,
      std::function<void(O&, const nlohmann::json&)> set,
      std::function<bool(const O&)> valid = [](const O&) { return true; }) {
    rows_.push_back({std::move(spec), std::move(get), std::move(set), std::move(valid)});
    return *this;
  }
  // A check across rows (P1 <= P2), run after the rows' own: throws Error naming the keys.
  OptionTable& check(std::function<void(const O&)> check) {
    checks_.push_back(std::move(check));
    return *this;
  }

  const std::vector<OptionRow<O>>& rows() const { return rows_; }
  const OptionRow<O>* find(const std::string& key) const {
    for (const OptionRow<O>& row : rows_)
      if (row.spec.key == key) return &row;
    return nullptr;
  }

  // Every row's check, then the checks across rows, on options set from anywhere (code, flags,
  // a config): Error(Usage) "KEY must be EXPECTED, got VALUE".
  void validate(const O& o) const {
    for (const OptionRow<O>& row : rows_)
      if (!row.valid(o))
        throw_usage_error(row.spec.key, " must be ", row.spec.expected, ", got ",
                          row.get(o).dump());
    for (const auto& c : checks_) c(o);
  }

  // The config keys of the table present in `section` (relative paths against `base`), checked
  // as they are read; then the checks across rows, reported at the section.
  void read(JsonSection& section, O& o, const std::filesystem::path& base = {}) const {
    for (const OptionRow<O>& row : rows_) {
      if (!row.spec.in_config) continue;
      const nlohmann::json* value = section.find(row.spec.key.c_str());
      if (!value || (value->is_null() && !row.spec.nullable)) continue;
      if (const std::string wrong = type_mismatch(row.spec, *value); !wrong.empty())
        section.fail(row.spec.key, wrong);
      row.set(o, resolved(row.spec, *value, base));
      section.require(row.valid(o), row.spec.key.c_str(), row.spec.expected);
    }
    try {
      for (const auto& c : checks_) c(o);
    } catch (const Error& e) {
      section.fail("", std::string("options that the stage accepts (") + e.what() + ")");
    }
  }

  // The config rows' values: the resolved config's section.
  void write(const O& o, nlohmann::json& section) const {
    for (const OptionRow<O>& row : rows_)
      if (row.spec.in_config) section[row.spec.key] = row.get(o);
  }
  // Every row's value, config-only or not: the sidecar's `params`.
  nlohmann::json params(const O& o) const {
    nlohmann::json out = nlohmann::json::object();
    for (const OptionRow<O>& row : rows_) out[row.spec.key] = row.get(o);
    return out;
  }

 private:
  static nlohmann::json resolved(const OptionSpec& spec, const nlohmann::json& value,
                                 const std::filesystem::path& base) {
    if (spec.type != OptionType::Path || !value.is_string() || base.empty()) return value;
    const std::filesystem::path p = value.get<std::string>();
    if (p.empty()) return nullptr;
    return (p.is_absolute() ? p : base / p).lexically_normal().string();
  }

  std::vector<OptionRow<O>> rows_;
  std::vector<std::function<void(const O&)>> checks_;
};

// The one table `make` builds, made on first use: a stage's `x_options()` is
// `return io::table_of<make_x_options>();`.
template <auto make>
const auto& table_of() {
  static const auto table = make();
  return table;
}

}  // namespace diastereo::io
