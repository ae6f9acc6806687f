// The ways a mask file is named: "FILE[:GROW]" on the command line, a string or an object in a
// config (docs/masks.md).

#include <charconv>

#include "diastereo/core/error.hpp"
#include "diastereo/mask/mask.hpp"

namespace diastereo::mask {
namespace {

namespace fs = std::filesystem;

std::optional<int> whole_number(const std::string& text) {
  int value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] =
      std::from_chars(text.data() + (!text.empty() && text[0] == '+'), end, value);
  if (ec != std::errc() || ptr != end || text.empty()) return std::nullopt;
  return value;
}

}  // namespace

MaskFile parse_mask_argument(const std::string& text, const std::string& flag) {
  MaskFile mask;
  const std::size_t colon = text.rfind(':');
  std::string file = text;
  if (colon != std::string::npos) {
    // "C:\..." and names with a colon that is not followed by a number stay whole.
    if (const std::optional<int> grow = whole_number(text.substr(colon + 1))) {
      mask.grow_px = *grow;
      file = text.substr(0, colon);
    }
  }
  if (file.empty())
    throw_usage_error(flag, " ", text, ": expected FILE or FILE:GROW (GROW in pixels)");
  mask.file = fs::absolute(file);
  return mask;
}

std::vector<MaskFile> parse_mask_arguments(const std::vector<std::string>& texts,
                                           const std::string& flag) {
  std::vector<MaskFile> masks;
  for (const std::string& t : texts) masks.push_back(parse_mask_argument(t, flag));
  return masks;
}

MaskFile mask_file_from_json(const nlohmann::json& value, const fs::path& base_dir,
                             const std::string& where) {
  MaskFile mask;
  const auto resolve = [&](const std::string& f) {
    if (f.empty()) throw_input_error(where, ": an empty mask file name");
    const fs::path p(f);
    return p.is_absolute() ? p : base_dir / p;
  };
  if (value.is_string()) {
    mask.file = resolve(value.get<std::string>());
    return mask;
  }
  if (!value.is_object())
    throw_input_error(where, ": a mask is a file name or {\"file\", \"grow_px\", \"height\"}");
  for (const auto& [key, v] : value.items()) {
    if (key == "file" && v.is_string()) {
      mask.file = resolve(v.get<std::string>());
    } else if (key == "grow_px" && v.is_number_integer()) {
      mask.grow_px = v.get<int>();
    } else if (key == "height" && v.is_number()) {
      mask.height = v.get<double>();
    } else if (key == "height" && v.is_null()) {
      mask.height.reset();
    } else {
      throw_input_error(where, ".", key,
                        key == "file" || key == "grow_px" || key == "height"
                            ? ": wrong type (file: a string, grow_px: a whole number of pixels, "
                              "height: metres)"
                            : ": unknown key (a mask has file, grow_px and height)");
    }
  }
  if (mask.file.empty()) throw_input_error(where, ": a mask needs \"file\"");
  return mask;
}

nlohmann::json to_json(const MaskFile& mask) {
  return {{"file", mask.file.string()},
          {"grow_px", mask.grow_px},
          {"height", mask.height ? nlohmann::json(*mask.height) : nlohmann::json()}};
}

nlohmann::json to_json(const std::vector<MaskFile>& masks) {
  nlohmann::json out = nlohmann::json::array();
  for (const MaskFile& m : masks) out.push_back(to_json(m));
  return out;
}

}  // namespace diastereo::mask
