#include "diastereo/io/options.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

namespace diastereo::io {
namespace {

using nlohmann::json;

bool is_list_of(const json& v, int count, bool (*element)(const json&)) {
  if (!v.is_array() || (count > 0 && static_cast<int>(v.size()) != count)) return false;
  return std::all_of(v.begin(), v.end(), element);
}

std::string list_of(int count, const char* what) {
  return count > 0 ? "a list of " + std::to_string(count) + " " + what
                   : std::string("a list of ") + what;
}

std::string number_text(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

NumberCheck at_least(double low) {
  return {[low](double v) { return v >= low; }, ">= " + number_text(low)};
}

NumberCheck positive() {
  return {[](double v) { return v > 0 && std::isfinite(v); }, "positive"};
}

NumberCheck from_to(double low, double high) {
  return {[low, high](double v) { return v >= low && v <= high; },
          "from " + number_text(low) + " to " + number_text(high)};
}

std::string OptionSpec::flag() const {
  std::string f = "--" + key;
  std::replace(f.begin(), f.end(), '_', '-');
  return f;
}

std::string type_mismatch(const OptionSpec& spec, const json& v) {
  if (v.is_null()) return spec.nullable || spec.type == OptionType::Path ? "" : "not null";
  switch (spec.type) {
    case OptionType::Bool: return v.is_boolean() ? "" : "true or false";
    case OptionType::MaybeBool: return v.is_boolean() ? "" : "true, false or null";
    case OptionType::Integer:
      if (!v.is_number_integer()) return "an integer";
      return integer_fits<int>(v)
                 ? ""
                 : "an integer from " + std::to_string(std::numeric_limits<int>::min()) + " to " +
                       std::to_string(std::numeric_limits<int>::max());
    case OptionType::Number: return v.is_number() ? "" : "a number";
    case OptionType::Text:
    case OptionType::Path: return v.is_string() ? "" : "a string";
    case OptionType::Name:
      return v.is_string() && std::find(spec.names.begin(), spec.names.end(),
                                        v.get<std::string>()) != spec.names.end()
                 ? ""
                 : or_list(spec.names);
    case OptionType::Integers:
      return is_list_of(v, spec.count, integer_fits<int>) ? "" : list_of(spec.count, "integers");
    case OptionType::Numbers:
      return is_list_of(v, spec.count, [](const json& e) { return e.is_number(); })
                 ? ""
                 : list_of(spec.count, "numbers");
    case OptionType::Texts:
      return is_list_of(v, 0, [](const json& e) { return e.is_string(); }) ? ""
                                                                           : "a list of strings";
  }
  return "a value of another type";
}

}  // namespace diastereo::io
