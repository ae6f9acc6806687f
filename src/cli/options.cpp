#include "diastereo/cli/options.hpp"

namespace diastereo::cli {
namespace {

using io::OptionType;
using nlohmann::json;

std::string flag_names(const io::OptionSpec& spec) {
  std::string names = spec.flag();
  if (spec.type == OptionType::Bool) names += ",!--no-" + names.substr(2);
  for (const std::string& former : spec.former_flags) names += "," + former;
  return names;
}

// A command-line word as the JSON value of the row's type (or as text, for type_mismatch to
// refuse with what it must be).
json value_of(const io::OptionSpec& spec, const std::string& word) {
  switch (spec.type) {
    case OptionType::MaybeBool:
      if (word == "on" || word == "true") return true;
      if (word == "off" || word == "false") return false;
      if (word == "auto" || word == "null") return nullptr;
      return word;
    case OptionType::Integer:
    case OptionType::Number:
      // A number that may be absent: null, none, or inf (no limit, no weight).
      if (spec.nullable && (word == "null" || word == "none" || word == "inf")) return nullptr;
      [[fallthrough]];
    case OptionType::Integers:
    case OptionType::Numbers:
      try {
        const json v = json::parse(word);
        if (v.is_number()) return v;
      } catch (const json::exception&) {
      }
      return word;
    default: return word;
  }
}

std::string what_it_must_be(const io::OptionSpec& spec) {
  switch (spec.type) {
    case OptionType::MaybeBool: return "on, off or auto";
    default: return {};
  }
}

std::string type_name(const io::OptionSpec& spec) {
  switch (spec.type) {
    case OptionType::Bool: return "";
    case OptionType::MaybeBool: return "{on,off,auto}";
    case OptionType::Integer: return "INT";
    case OptionType::Number: return "FLOAT";
    case OptionType::Text: return "TEXT";
    case OptionType::Path: return "FILE";
    case OptionType::Texts: return "TEXT";
    case OptionType::Name: {
      std::string names;
      for (const std::string& n : spec.names) names += (names.empty() ? "" : ",") + n;
      return "{" + names + "}";
    }
    case OptionType::Integers: return "INT";  // CLI11 adds " x N"
    case OptionType::Numbers: return "FLOAT";
  }
  return "";
}

std::string help_of(const io::OptionSpec& spec) {
  std::string help = spec.help;
  if (!spec.unit.empty()) help += " (" + spec.unit + ")";
  return help;
}

std::string default_text(const json& current) {
  if (current.is_null()) return "";
  if (current.is_string()) return current.get<std::string>();
  if (current.is_array()) {
    std::string text;
    for (const json& v : current)
      text += (text.empty() ? "" : " ") + (v.is_string() ? v.get<std::string>() : v.dump());
    return text;
  }
  return current.dump();
}

}  // namespace

void add_option_row(CLI::App& app, const io::OptionSpec& spec, const json& current,
                    std::function<std::string(const json&)> assign) {
  const std::string flag = spec.flag();
  const auto take = [spec, flag, assign](const json& value) {
    std::string wrong = io::type_mismatch(spec, value);
    if (!wrong.empty() && !what_it_must_be(spec).empty()) wrong = what_it_must_be(spec);
    if (wrong.empty()) wrong = assign(value);
    if (!wrong.empty())
      throw CLI::ValidationError(flag,
                                 "must be " + wrong + ", got " +
                                     (value.is_string() ? value.get<std::string>() : value.dump()));
  };
  if (spec.type == OptionType::Bool) {
    const std::string on =
        current == json(true) ? " (default: on; --no-" + flag.substr(2) + " turns it off)" : "";
    app.add_flag_function(
        flag_names(spec), [take](std::int64_t count) { take(json(count > 0)); },
        help_of(spec) + on);
    return;
  }
  CLI::Option* option = nullptr;
  if (spec.type == OptionType::Texts) {
    // Repeated: each --key VALUE adds one string.
    option = app.add_option_function<std::vector<std::string>>(
        flag_names(spec), [take](const std::vector<std::string>& words) { take(json(words)); },
        help_of(spec));
    option->take_all();
  } else if (spec.type == OptionType::Integers || spec.type == OptionType::Numbers) {
    option = app.add_option_function<std::vector<std::string>>(
        flag_names(spec),
        [spec, take](const std::vector<std::string>& words) {
          json list = json::array();
          for (const std::string& w : words) list.push_back(value_of(spec, w));
          take(list);
        },
        help_of(spec));
    option->expected(spec.count);
  } else {
    option = app.add_option_function<std::string>(
        flag_names(spec), [spec, take](const std::string& word) { take(value_of(spec, word)); },
        help_of(spec));
  }
  option->type_name(type_name(spec));
  if (const std::string text = default_text(current); !text.empty())
    option->default_str(text);
  else if (spec.type == OptionType::MaybeBool)
    option->default_str("auto");
}

}  // namespace diastereo::cli
